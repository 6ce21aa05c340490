"""``python -m synthesis train CORPUS --aam MODEL.npz -o VOICE``: train a voice."""

from __future__ import annotations

import argparse
from pathlib import Path

# Library arguments whose flags are named otherwise (synthesis/cli.py).
ARGUMENT_FLAGS = {"mdl_factor": "--mdl"}


def add_parser(subparsers, name: str) -> None:
    parser = subparsers.add_parser(
        name,
        help="train the CAT-HMM synthesis model (a voice) from a corpus and an AAM",
        description="Encode every training sentence of CORPUS with the AAM, and train cluster-adaptive HMMs "
        "(a bias cluster and one cluster per emotion, each with its own decision trees) over the AAM parameters "
        "and their deltas, WORLD's acoustic features of the sentences' audio (mel-cepstrum, log F0 with voicing, "
        "band aperiodicities; each stream with its own trees), and one duration model that times them all. "
        "Writes the voice directory VOICE.",
    )
    parser.add_argument("corpus", type=Path)
    parser.add_argument("--aam", type=Path, required=True, help="model file from build-aam")
    parser.add_argument("-o", "--output", type=Path, required=True, help="voice directory to create")
    parser.add_argument(
        "--realign",
        type=int,
        default=0,
        help="Viterbi re-alignment rounds of the states within each phone, on the spectrum when the voice has "
        "speech (default 0: equal shares of each phone)",
    )
    parser.add_argument(
        "--mdl",
        type=float,
        default=2.0,
        help="MDL factor of the tree-growing criterion (default 2; larger gives smaller trees)",
    )
    add_streams_argument(parser)
    parser.add_argument(
        "--speech-from",
        type=Path,
        metavar="VOICE",
        help="take the acoustic streams of VOICE, trained on the same corpus without re-alignment, instead of "
        "training them again (they do not depend on the AAM: the voices of one corpus's AAM kinds share them)",
    )
    parser.set_defaults(run=run)


def add_streams_argument(parser) -> None:
    """``--streams av|video``, shared with build-voice."""
    parser.add_argument(
        "--streams",
        choices=("av", "video"),
        default="av",
        help="av: the face and the speech (default); video: the face alone, which then speaks with "
        "festival or espeak-ng",
    )


def print_speech_notes(info: dict) -> None:
    """One line per clip whose audio was left out of the speech streams."""
    for note in info.get("speech_notes", []):
        print(f"note: {note}")


def run(args: argparse.Namespace) -> int:
    from synthesis import EMOTIONS
    from synthesis.commands.progress import CountBar
    from synthesis.voice import train_voice

    with CountBar("training", "step") as bar:
        voice = train_voice(
            args.corpus,
            args.aam,
            args.output,
            realign=args.realign,
            mdl_factor=args.mdl,
            streams=args.streams,
            speech_from=args.speech_from,
            progress=bar,
        )
    info = voice.info
    print_speech_notes(info)
    print(
        f"wrote {args.output}: {info['sentences']} sentences, {info['phones']} phones, {info['leaves']} leaves, "
        f"{info['seconds']:.0f} s"
    )
    untrained = [e for e in EMOTIONS if e not in info["emotions_trained"]]
    if untrained:
        print(
            f"note: the corpus has no training sentences in {', '.join(untrained)}; say refuses weight on them "
            "(add recordings with import-recording --emotion NAME and train again)"
        )
    return 0
