"""``python -m synthesis build-aam CORPUS -o MODEL.npz --kind KIND``: build an AAM."""

from __future__ import annotations

import argparse
from pathlib import Path

from synthesis.aam.model import KINDS


def add_parser(subparsers, name: str) -> None:
    parser = subparsers.add_parser(
        name,
        help="build an active appearance model from a corpus",
        description="Build one of the paper's AAMs from a corpus: base (Cootes et al.), decomp (pose and "
        "blink "
        "modes), regions (upper/lower face) or full (regions + static teeth + hair, ears and neck).",
    )
    parser.add_argument("corpus", type=Path, help="corpus directory (with corpus.json)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="model file to write (.npz)")
    parser.add_argument("--kind", choices=KINDS, default="base")
    parser.add_argument("--modes", type=int, default=17, help="number of parameters (default 17)")
    parser.add_argument(
        "--train-frames",
        type=int,
        default=71,
        help="labelled frames to build from, spread over emotions and visemes (default 71)",
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from synthesis.aam import AAM, TrainingSet, save_model
    from synthesis.corpus import Corpus
    from synthesis.errors import UsageError
    from synthesis.files import check_parent

    if args.output.suffix != ".npz":
        raise UsageError(f"--output {str(args.output)!r} must end in .npz")
    check_parent(args.output)
    if args.modes < 1:
        raise UsageError(f"--modes {args.modes} must be >= 1")
    corpus = Corpus.open(args.corpus)
    data = TrainingSet.from_corpus(corpus, args.train_frames)
    try:
        model = AAM(args.kind, args.modes).fit(data)
    except ValueError as error:
        raise UsageError(str(error)) from error
    save_model(model, args.output)
    print(
        f"wrote {args.output}: AAM {args.kind}, {model.n_modes} modes ({', '.join(model.mode_names_)}), "
        f"{model.reference_.n_pixels} pixels, built from {len(data.frames)} frames"
    )
    return 0
