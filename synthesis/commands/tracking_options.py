"""The options ``track`` and ``import-recording`` share: the labelled frames, a model to fit
instead of one built from them, and the fitter's refinement."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_tracking_options(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--labels",
        type=Path,
        help="directory of <frame-index>.pts files (iBUG format); without it, landmarks are found on frames "
        "that cover the recording's poses and mouth shapes by dlib (pip install '.[landmarks]')",
    )
    parser.add_argument("--aam", type=Path, help="fit this model instead of building one from the labels")
    parser.add_argument(
        "--refine",
        type=int,
        default=0,
        help="alternating inverse-compositional iterations per frame after the fast fit (0-10; "
        "about 10%% lower error, about 3 ms a frame each)",
    )


def labelled_frames(args: argparse.Namespace) -> tuple[dict, str]:
    """The hand-labelled frames of ``--labels``, or frames labelled by dlib (with a progress bar),
    and how to name them in messages."""
    from synthesis.commands.progress import CountBar
    from synthesis.fitting.autolabel import labels_for

    with CountBar("finding landmarks", "frame") as bar:
        return labels_for(args.video, args.labels, progress=bar.tick, on_start=bar.start)


def model_to_fit(args: argparse.Namespace):
    """The ``--aam`` model, or None to build one from the labels; checks ``--refine`` first."""
    from synthesis.errors import UsageError

    if not 0 <= args.refine <= 10:
        raise UsageError(f"--refine {args.refine} must be within 0-10")
    if args.aam is None:
        return None
    from synthesis.aam import load_model

    return load_model(args.aam)
