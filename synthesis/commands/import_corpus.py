"""``python -m synthesis import-corpus DIR -o CORPUS --layout plain|ravdess|crema-d|mead``."""

from __future__ import annotations

import argparse
from pathlib import Path

from synthesis.corpus_import import LAYOUTS


def add_parser(subparsers, name: str) -> None:
    parser = subparsers.add_parser(
        name,
        help="turn a folder of recordings into a corpus (landmarks found, tracked, phones aligned)",
        description="Find the clips of DIR by its layout (plain: a clips.csv of video, transcript, emotion, kind "
        "and optionally audio and split; ravdess, crema-d, mead: those corpora's file names), and add each to "
        "CORPUS as import-recording does, with landmarks found by dlib. An interrupted import resumes: clips "
        "already in CORPUS are skipped. Then: build-voice CORPUS -o VOICE (docs/corpus-format.md).",
    )
    parser.add_argument("folder", type=Path, help="the folder of recordings")
    parser.add_argument("-o", "--output", type=Path, required=True, help="corpus directory (new or to resume)")
    parser.add_argument("--layout", choices=LAYOUTS, default="plain", help="how the folder names its clips")
    parser.add_argument(
        "--aligner", default="pocketsphinx", help="pocketsphinx (default, US English) or dtw (other languages)"
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from synthesis.commands.progress import CountBar
    from synthesis.corpus_import import import_folder

    with CountBar("importing", "clip") as bar:
        counts = import_folder(args.folder, args.output, args.layout, aligner=args.aligner, progress=bar)
    left_out = "; ".join(f"{n} {reason}" for reason, n in counts["left out"].items())
    print(
        f"{args.output}: {counts['imported']} clips imported, {counts['already there']} already there"
        + (f"; left out: {left_out}" if left_out else "")
    )
    return 0
