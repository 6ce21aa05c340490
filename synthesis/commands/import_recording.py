"""``python -m synthesis import-recording VIDEO --labels DIR --transcript TEXT -o CORPUS``."""

from __future__ import annotations

import argparse
from pathlib import Path

from synthesis import EMOTIONS
from synthesis.commands.tracking_options import add_tracking_options, model_to_fit


def add_parser(subparsers, name: str) -> None:
    parser = subparsers.add_parser(
        name,
        help="add a recording of your own to a corpus (tracked landmarks + aligned phones)",
        description="Track every frame of VIDEO with a person-specific AAM built from the hand-labelled "
        "frames in DIR (<frame-index>.pts, iBUG format) or, without --labels, from frames labelled by dlib; "
        "time the transcript's phones in the recording's audio (forced alignment with pocketsphinx's US "
        "English model, or --aligner dtw); and write the clip into CORPUS (created if new, added to if it is "
        "a corpus already). build-aam, train and say then work on it (docs/corpus-format.md).",
    )
    parser.add_argument("video", type=Path, help="video file with sound (anything ffmpeg reads)")
    parser.add_argument("--transcript", default="", help="the words spoken (needed for speech clips)")
    parser.add_argument("--emotion", default="neutral", help=f"one of {', '.join(EMOTIONS)} (default neutral)")
    parser.add_argument(
        "--kind",
        default="speech",
        help="speech (default), or rotation / blink for the clips of the pose and blink modes (paper 3.1-3.2)",
    )
    parser.add_argument("--split", default="train", help="train (default) or test (held out)")
    parser.add_argument(
        "--aligner",
        default="pocketsphinx",
        help="pocketsphinx (default: forced alignment, US English), or dtw (espeak-ng's speech of the "
        "transcript warped onto the recording, for other languages)",
    )
    add_tracking_options(parser)
    parser.add_argument("-o", "--output", type=Path, required=True, help="corpus directory (new or existing)")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from synthesis.commands.progress import CountBar
    from synthesis.importing import import_recording

    model = model_to_fit(args)
    with CountBar("finding landmarks", "frame") as finding, CountBar("tracking", "frame") as bar:
        entry = import_recording(
            args.video,
            args.labels,
            args.output,
            transcript=args.transcript,
            emotion=args.emotion,
            kind=args.kind,
            split=args.split,
            model=model,
            refine=args.refine,
            progress=bar.tick,
            on_start=bar.start,
            aligner=args.aligner,
            label_progress=finding.tick,
            on_label_start=finding.start,
        )
    tracking = entry["tracking"]
    print(
        f"wrote clip {entry['id']} ({entry['kind']}, {entry['emotion']}, {entry['frames']} frames) into "
        f"{args.output}: {tracking['reinitialised']} frames re-initialised, {tracking['lost']} lost, median fit "
        f"error {tracking['fit_error_median']:.1f} grey levels"
    )
    return 0
