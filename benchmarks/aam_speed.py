"""AAM rendering and encoding speed, side by side with menpofit on the same frames and model size.

    .venv/bin/python benchmarks/aam_speed.py [--corpus var/corpus/default] [--repeats 500]

Both run on one core (``taskset -c 0``, one BLAS thread). menpofit is installed on first use into
its own venv under var/peers/menpofit (``pip install menpo menpofit "numpy<2" "scipy<1.14"``),
never into the project's. Targets (issue 4): rendering >= 500 frames/s and encoding (image +
landmarks -> parameters) >= 300 frames/s at 256x256.
"""

from __future__ import annotations

import argparse
import datetime
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import rerun_on_one_core  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", type=Path, default=ROOT / "var" / "corpus" / "default")
    parser.add_argument("--repeats", type=int, default=500)
    parser.add_argument("--kinds", default="base,decomp,regions,full")
    args = parser.parse_args()
    rerun_on_one_core()

    import cv2
    import numpy as np
    from machine import describe
    from menpofit_peer import run_peer

    from synthesis.aam import AAM, TrainingSet
    from synthesis.corpus import Corpus
    from synthesis.pointsets import write_pts

    corpus = Corpus.open(args.corpus)
    data = TrainingSet.from_corpus(corpus)
    test_clips = corpus.clips("speech", "test")[:3]
    tests = [
        (img, lm) for clip in test_clips for img, lm in zip(corpus.frames(clip), corpus.landmarks(clip), strict=True)
    ]
    rng = np.random.default_rng(0)
    ours = {}
    for kind in args.kinds.split(","):
        model = AAM(kind).fit(data)
        params = rng.standard_normal((args.repeats, model.n_modes)) * model.mode_sd_
        start = time.perf_counter()
        for p in params:
            model.render(p)
        render = (time.perf_counter() - start) / args.repeats
        start = time.perf_counter()
        for image, landmarks in tests:
            model.encode(image, landmarks)
        encode = (time.perf_counter() - start) / len(tests)
        ours[kind] = (render, encode, model.reference_.n_pixels)
    peer = None
    with tempfile.TemporaryDirectory() as scratch:
        scratch = Path(scratch)
        (scratch / "train").mkdir()
        (scratch / "test").mkdir()
        face = corpus.face_points
        for i, (image, landmarks) in enumerate(zip(data.frames.images, data.frames.landmarks, strict=True)):
            cv2.imwrite(str(scratch / "train" / f"{i:03d}.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
            write_pts(scratch / "train" / f"{i:03d}.pts", landmarks[face])
        for i, (image, landmarks) in enumerate(tests):
            cv2.imwrite(str(scratch / "test" / f"{i:03d}.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
            write_pts(scratch / "test" / f"{i:03d}.pts", landmarks[face])
        width, height = AAM("base").fit(data).reference_.size
        diagonal = float(np.hypot(width, height))
        peer = run_peer("menpofit_aam.py", scratch, 17, f"{diagonal:.1f}", min(args.repeats, 200))
    print(f"date: {datetime.date.today()}  machine: {describe()}  (one core, one BLAS thread)")
    print(
        f"frames: {data.frames.images.shape[2]}x{data.frames.images.shape[1]}, 17 modes, "
        f"{len(data.frames)} training frames, {len(tests)} test frames"
    )
    print(
        f"{'system':24s} {'pixels':>7s} {'render ms':>10s} {'render fps':>11s} {'encode ms':>10s} {'encode fps':>11s}"
    )
    for kind, (render, encode, pixels) in ours.items():
        print(
            f"{'ours ' + kind:24s} {pixels:7d} {render * 1e3:10.2f} {1 / render:11.0f} {encode * 1e3:10.2f} "
            f"{1 / encode:11.0f}"
        )
    if peer:
        print(
            f"{'menpofit HolisticAAM':24s} {peer['n_pixels']:7d} {peer['render_s'] * 1e3:10.2f} "
            f"{1 / peer['render_s']:11.0f} {peer['encode_s'] * 1e3:10.2f} {1 / peer['encode_s']:11.0f}"
        )
        base_render, base_encode, _ = ours["base"]
        print(
            f"speed-up of ours (base) over menpofit: render x{peer['render_s'] / base_render:.1f}, "
            f"encode x{peer['encode_s'] / base_encode:.1f}  (menpofit's instance() draws only the reference "
            "frame; ours draws the whole frame)"
        )


if __name__ == "__main__":
    main()
