"""``python -m synthesis track VIDEO --labels DIR -o TRACK.npz [--aam MODEL.npz]``: track a face."""

from __future__ import annotations

import argparse
from pathlib import Path

from synthesis.commands.build_aam import MAX_MODES
from synthesis.commands.tracking_options import add_tracking_options, labelled_frames, model_to_fit


def add_parser(subparsers, name: str) -> None:
    parser = subparsers.add_parser(
        name,
        help="track a face through a video with an AAM",
        description="Fit an AAM to every frame of VIDEO, warm-started from the previous frame, with "
        "failure detection and re-initialisation from a face detection. DIR holds <frame-index>.pts files "
        "(iBUG format, frame index from 0) for a few hand-labelled frames; without --labels, dlib finds the "
        "landmarks on frames chosen to cover the video's poses and mouth shapes. A person-specific AAM is built "
        "from the labelled frames unless --aam is given. Writes TRACK.npz with landmarks, params, fit_error, "
        "reinitialised, lost and fps (docs/cli.md).",
    )
    parser.add_argument("video", type=Path, help="video file (anything ffmpeg reads)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="track file to write (.npz)")
    parser.add_argument("--overwrite", action="store_true", help="replace OUTPUT if it exists (refused otherwise)")
    parser.add_argument("--modes", type=int, default=17, help="modes of the model built from the labels")
    add_tracking_options(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from synthesis.commands.progress import CountBar
    from synthesis.errors import UsageError
    from synthesis.files import check_output
    from synthesis.fitting.recording import track_recording
    from synthesis.fitting.trackfile import save_track

    if args.output.suffix != ".npz":
        raise UsageError(f"--output {str(args.output)!r} must end in .npz")
    check_output(args.output, overwrite=args.overwrite)
    if not args.video.is_file():
        raise UsageError(f"video {str(args.video)!r} does not exist")
    if not 1 <= args.modes <= MAX_MODES:
        raise UsageError(f"--modes {args.modes} must be from 1 to {MAX_MODES}")
    model = model_to_fit(args)
    labels, source = labelled_frames(args)
    with CountBar("tracking", "frame") as bar:
        recording = track_recording(
            args.video,
            labels,
            source,
            model=model,
            n_modes=args.modes,
            refine=args.refine,
            progress=bar.tick,
            on_start=bar.start,
        )
    save_track(
        args.output, recording.track, video=str(args.video), scheme=recording.scheme.name, labelled=recording.labelled
    )
    track = recording.track
    tracked = len(track.fit_error) - len(recording.labelled)
    print(
        f"wrote {args.output}: {len(track.fit_error)} frames ({len(recording.labelled)} labelled, {tracked} tracked), "
        f"{int(track.reinitialised.sum())} re-initialised, {int(track.lost.sum())} lost, "
        f"median fit error {float(np.median(track.fit_error)):.1f} grey levels"
    )
    return 0
