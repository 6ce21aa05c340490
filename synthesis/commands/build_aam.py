"""``python -m synthesis build-aam (CORPUS | --images DIR) -o MODEL.npz --kind KIND``: build an AAM."""

from __future__ import annotations

import argparse
from pathlib import Path

from synthesis.aam.model import KINDS

# More modes than any face needs (the paper uses 17) and than a PCA of a corpus's frames can give.
MAX_MODES = 200

# Library arguments whose flags are named otherwise (synthesis/cli.py).
ARGUMENT_FLAGS = {"n_frames": "--train-frames"}


def add_parser(subparsers, name: str) -> None:
    parser = subparsers.add_parser(
        name,
        help="build an active appearance model from a corpus or from hand-labelled images",
        description="Build one of the paper's AAMs from a corpus: base (Cootes et al.), decomp (pose and "
        "blink modes), regions (upper/lower face) or full (regions + static teeth + hair, ears and neck). "
        "With --images, build from hand-labelled frames instead: image files with iBUG .pts files beside "
        "them (68-point iBUG or the project's 106-point scheme); such a set has no rotation or blink clip, "
        "so it builds the base model.",
    )
    parser.add_argument("corpus", type=Path, nargs="?", help="corpus directory (with corpus.json)")
    parser.add_argument("--images", type=Path, help="directory of labelled images (NAME.png + NAME.pts)")
    parser.add_argument("-o", "--output", type=Path, required=True, help="model file to write (.npz)")
    parser.add_argument("--overwrite", action="store_true", help="replace OUTPUT if it exists (refused otherwise)")
    parser.add_argument("--kind", choices=KINDS, default="base")
    parser.add_argument("--modes", type=int, default=17, help="number of parameters (default 17)")
    parser.add_argument(
        "--train-frames",
        type=int,
        default=71,
        help="labelled frames to choose from a corpus, spread over emotions and visemes (default 71)",
    )
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from synthesis.aam import TrainingSet, save_model
    from synthesis.corpus import Corpus
    from synthesis.errors import UsageError
    from synthesis.files import check_output

    if args.output.suffix != ".npz":
        raise UsageError(f"--output {str(args.output)!r} must end in .npz")
    check_output(args.output, overwrite=args.overwrite)
    if not 1 <= args.modes <= MAX_MODES:
        raise UsageError(f"--modes {args.modes} must be from 1 to {MAX_MODES}")
    if (args.corpus is None) == (args.images is None):
        raise UsageError("give either a CORPUS directory or --images DIR, not both and not neither")
    check_settings(args.kind, args.modes)  # before any frame is read
    if args.images is not None:
        data = TrainingSet.from_images(args.images)
        source = str(args.images)
    else:
        from synthesis.commands.progress import CountBar

        corpus = Corpus.open(args.corpus)
        with CountBar("reading frames", "clip") as bar:
            data = TrainingSet.from_corpus(corpus, args.train_frames, progress=bar)
        source = str(args.corpus)
    model = fit_buildable(data, args.kind, args.modes, source)
    save_model(model, args.output)
    print(
        f"wrote {args.output}: AAM {model.kind}, {model.n_modes} modes ({', '.join(model.mode_names_)}), "
        f"{model.reference_.n_pixels} pixels, built from {len(data.frames)} frames"
    )
    return 0


def check_settings(kind: str, n_modes: int) -> None:
    """Refuse a kind and a number of modes that no corpus could build (too few for its semantic modes)."""
    from synthesis.aam import AAM
    from synthesis.errors import UsageError

    try:
        AAM(kind, n_modes)
    except ValueError as error:
        raise UsageError(str(error)) from error


def fit_buildable(data, kind: str, n_modes: int, source: str):
    """The AAM of ``kind`` built from ``data`` (a TrainingSet read from ``source``), or, when the data
    cannot give that kind, the richest kind they can, with a note on standard error saying what
    is missing (``training.buildable_kind``)."""
    import sys

    from synthesis.aam import AAM
    from synthesis.aam.training import buildable_kind
    from synthesis.errors import UsageError

    check_enough_frames(len(data.frames), n_modes, source)
    built, note = buildable_kind(kind, data)
    if note:
        print(f"note: {note}", file=sys.stderr)
    try:
        return AAM(built, n_modes).fit(data)
    except ValueError as error:
        raise UsageError(str(error)) from error


def check_enough_frames(n_frames: int, n_modes: int, source: str) -> None:
    """PCA of n frames has at most n - 1 modes: refuse to promise more."""
    from synthesis.errors import UsageError

    if n_modes > n_frames - 1:
        raise UsageError(
            f"--modes {n_modes} needs at least {n_modes + 1} labelled frames but {source} has {n_frames}: "
            f"use --modes {max(n_frames - 1, 1)} or label more frames"
        )
