"""``python -m synthesis reconstruction CORPUS -o OUTDIR``: the paper's Fig. 3 experiment."""

from __future__ import annotations

import argparse
from pathlib import Path

from synthesis.aam.model import KINDS
from synthesis.commands.progress import frame_bar

# Library arguments whose flags are named otherwise (synthesis/cli.py).
ARGUMENT_FLAGS = {"n_frames": "--train-frames"}


def add_parser(subparsers, name: str) -> None:
    parser = subparsers.add_parser(
        name,
        help="measure each AAM's reconstruction error over a corpus (paper Fig. 3)",
        description="Build every kind of AAM at several mode counts, measure the reconstruction error on "
        "every "
        "frame of the corpus, and write reconstruction.json, the Fig. 3(a)/(b) plots and Fig. 1 mode "
        "pictures into OUTDIR.",
    )
    parser.add_argument("corpus", type=Path)
    parser.add_argument("-o", "--output", type=Path, required=True, help="directory for the results")
    parser.add_argument("--kinds", default=",".join(KINDS), help=f"comma-separated (default {','.join(KINDS)})")
    parser.add_argument("--max-modes", type=int, default=17)
    parser.add_argument("--train-frames", type=int, default=71)
    parser.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    import json

    from synthesis.aam.figures import mode_sheet, plot_mean_error, plot_sentence_errors
    from synthesis.aam.reconstruction import default_mode_counts, run_reconstruction
    from synthesis.corpus import Corpus
    from synthesis.errors import UsageError
    from synthesis.files import check_new_directory, staged_directory

    kinds = [k.strip() for k in args.kinds.split(",") if k.strip()]
    unknown = [k for k in kinds if k not in KINDS]
    if unknown or not kinds:
        raise UsageError(f"--kinds {args.kinds!r}: choose from {', '.join(KINDS)}")
    if args.max_modes < 5:
        raise UsageError(f"--max-modes {args.max_modes} must be >= 5")
    out = args.output
    check_new_directory(out)
    corpus = Corpus.open(args.corpus)
    result, models = run_reconstruction(
        corpus, kinds, default_mode_counts(args.max_modes), args.train_frames, progress=frame_bar("measuring")
    )
    with staged_directory(out) as temporary:
        (temporary / "reconstruction.json").write_text(json.dumps(result.as_json(), indent=1) + "\n")
        plot_mean_error(result, temporary / "fig3a_mean_error.png")
        plot_sentence_errors(result, temporary / "fig3b_sentence_max_error.png")
        for kind in ("base", "decomp"):
            if kind in models:
                mode_sheet(models[kind], temporary / f"fig1_modes_{kind}.png")
    for kind in kinds:
        errors = ", ".join(f"{e:.2f}" for e in result.mean_error[kind])
        print(f"{kind:8s} mean error at {result.modes} modes: {errors}")
    print(f"wrote {out}")
    return 0
