"""``python -m synthesis build-voice CORPUS -o VOICE``: the AAM and every stream's training in one step."""

from __future__ import annotations

import argparse
from pathlib import Path

from synthesis.aam.model import KINDS
from synthesis.commands.build_aam import MAX_MODES, check_settings, fit_buildable
from synthesis.commands.train import add_streams_argument, print_speech_notes

ARGUMENT_FLAGS = {"n_frames": "--train-frames", "mdl_factor": "--mdl"}


def add_parser(subparsers, name: str) -> None:
    parser = subparsers.add_parser(
        name,
        help="build the AAM and train the voice from a corpus, in one step",
        description="Build the richest AAM the corpus allows (full by default: regions, static teeth and the "
        "extended domain; without a rotation or blink clip, or without hair, ears and neck points, it says what "
        "is missing and builds the next kind down), then train the CAT-HMM voice over it and write VOICE, "
        "which say speaks with (docs/cli.md). The same as build-aam then train.",
    )
    parser.add_argument("corpus", type=Path, help="corpus directory (with corpus.json)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="voice directory to create")
    parser.add_argument("--kind", choices=KINDS, default="full", help="the AAM wanted (default full)")
    parser.add_argument("--modes", type=int, default=17, help="AAM parameters (default 17)")
    parser.add_argument(
        "--train-frames", type=int, default=71, help="frames the AAM is built from (default 71, fewer if fewer)"
    )
    parser.add_argument("--mdl", type=float, default=2.0, help="MDL factor of the tree growing (default 2)")
    parser.add_argument("--realign", type=int, default=0, help="Viterbi re-alignment rounds (default 0)")
    add_streams_argument(parser)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from synthesis.aam import TrainingSet
    from synthesis.commands.progress import CountBar
    from synthesis.corpus import Corpus
    from synthesis.errors import UsageError
    from synthesis.files import check_new_directory
    from synthesis.voice import train_voice

    check_new_directory(args.output)
    if not 1 <= args.modes <= MAX_MODES:
        raise UsageError(f"--modes {args.modes} must be from 1 to {MAX_MODES}")
    check_settings(args.kind, args.modes)
    corpus = Corpus.open(args.corpus)
    available = sum(c["frames"] for c in corpus.clips("speech", "train"))
    n_frames = min(args.train_frames, available)
    with CountBar("reading frames", "clip") as bar:
        data = TrainingSet.from_corpus(corpus, n_frames, progress=bar)
    aam = fit_buildable(data, args.kind, args.modes, str(args.corpus))
    print(f"AAM {aam.kind}: {aam.n_modes} modes ({', '.join(aam.mode_names_)}) from {len(data.frames)} frames")
    with CountBar("training", "step") as bar:
        voice = train_voice(
            args.corpus,
            aam,
            args.output,
            realign=args.realign,
            mdl_factor=args.mdl,
            streams=args.streams,
            progress=bar,
        )
    info = voice.info
    print_speech_notes(info)
    print(
        f"wrote {args.output}: {info['sentences']} sentences, {info['phones']} phones, {info['leaves']} leaves; "
        f'try: python -m synthesis say "Hello." --voice {args.output} -o hello.mp4'
    )
    return 0
