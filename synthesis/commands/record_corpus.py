"""``python -m synthesis record-corpus OUT``: record the default actor's audio-visual corpus."""

from __future__ import annotations

import argparse
from pathlib import Path

from synthesis.commands.progress import frame_bar


def add_parser(subparsers, name: str) -> None:
    parser = subparsers.add_parser(
        name,
        help="record the default actor's expressive audio-visual corpus",
        description="Record the default actor (a public-domain photograph animated with speech, "
        "expression, head motion and blinks) into a corpus directory: a head-rotation clip, a "
        "blink clip and N sentences per emotion. See docs/corpus-format.md.",
    )
    parser.add_argument("out", type=Path, help="corpus directory to create (must not exist, or be empty)")
    parser.add_argument("--sentences-per-emotion", type=int, required=True, metavar="N")
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0): one seed, identical files")
    parser.add_argument("--size", type=int, default=256, help="frame side in pixels (default 256)")
    parser.add_argument("--fps", type=float, default=25, help="frame rate (default 25)")
    parser.add_argument(
        "--test-fraction",
        type=float,
        default=0.2,
        help="share of each emotion's sentences held out for testing (default 0.2)",
    )
    parser.add_argument(
        "--speech",
        choices=("festival", "espeak"),
        default="festival",
        help="the actor's voice: festival's HMM voice cmu_us_slt_arctic_hts (default; Debian's "
        "festival and festvox-us-slt-hts) or espeak-ng's formant synthesis",
    )
    parser.add_argument("--preview", action="store_true", help="also write OUT/preview.png, a contact sheet")
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from synthesis.actor.corpus import record_corpus

    corpus = record_corpus(
        args.out,
        sentences_per_emotion=args.sentences_per_emotion,
        seed=args.seed,
        size=args.size,
        fps=args.fps,
        test_fraction=args.test_fraction,
        progress=frame_bar("recording"),
        preview=args.preview,
        speech=args.speech,
    )
    n_frames = sum(c["frames"] for c in corpus["clips"])
    print(f"wrote {args.out}: {len(corpus['clips'])} clips, {n_frames} frames at {corpus['fps']:g} fps")
    return 0
