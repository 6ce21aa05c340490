"""MLPG speed, side by side with nnmnkwii's ``mlpg`` on the same input (1,000 frames x 17 dims).

    .venv/bin/python benchmarks/mlpg_speed.py [--frames 1000] [--dims 17] [--repeats 300]

Both on one core with one BLAS thread. nnmnkwii is installed on first use into its own venv
under var/peers/nnmnkwii. Target (issue 5): within 1.5x of nnmnkwii. Beside them, generation
with global variance (``mlpg_gv``, which nnmnkwii does not have) asked for twice MLPG's variance,
its extra cost over plain MLPG (issue 18).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))
PEER = ROOT / "var" / "peers" / "nnmnkwii"
from machine import SINGLE_THREAD, rerun_on_one_core  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=1000)
    parser.add_argument("--dims", type=int, default=17)
    parser.add_argument("--repeats", type=int, default=300)
    args = parser.parse_args()
    rerun_on_one_core()
    import numpy as np
    from machine import describe

    from synthesis.hmm.gv import global_variance, mlpg_gv
    from synthesis.hmm.mlpg import mlpg, mlpg_dense

    rng = np.random.default_rng(0)
    means = rng.standard_normal((args.frames, 2 * args.dims))
    variances = rng.uniform(0.1, 1.0, (args.frames, 2 * args.dims))
    ours = mlpg(means, variances)
    start = time.perf_counter()
    for _ in range(args.repeats):
        mlpg(means, variances)
    ours_s = (time.perf_counter() - start) / args.repeats
    dense_error = float(np.abs(ours - mlpg_dense(means, variances)).max())
    target = np.log(2 * global_variance(ours))
    spread = np.full(args.dims, 0.1)
    start = time.perf_counter()
    for _ in range(max(args.repeats // 10, 3)):
        with_gv = mlpg_gv(means, variances, target, spread)
    gv_s = (time.perf_counter() - start) / max(args.repeats // 10, 3)
    gv_reached = float(np.median(global_variance(with_gv) / np.exp(target)))
    python = PEER / "bin" / "python"
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(PEER)], check=True)
        subprocess.run([str(python), "-m", "pip", "install", "-q", "numpy<2", "nnmnkwii"], check=True)
    with tempfile.TemporaryDirectory() as scratch:
        m, v, o = (str(Path(scratch) / n) for n in ("m.npy", "v.npy", "o.npy"))
        np.save(m, means)
        np.save(v, variances)
        result = subprocess.run(
            [
                str(python),
                str(Path(__file__).parent / "peers" / "nnmnkwii_mlpg.py"),
                m,
                v,
                str(args.repeats),
                o,
            ],
            capture_output=True,
            text=True,
            env={**os.environ, **SINGLE_THREAD},
        )
        peer = json.loads(result.stdout.strip().splitlines()[-1]) if result.returncode == 0 else None
        interior = float(np.abs(np.load(o)[2:-2] - ours[2:-2]).max()) if peer else None
    print(f"date: {datetime.date.today()}  machine: {describe()}  (one core, one BLAS thread)")
    print(f"input: {args.frames} frames x {args.dims} dims (statics + deltas, random means, variances in [0.1, 1])")
    print(f"ours (banded Cholesky, dpbsv): {ours_s * 1e3:.3f} ms   max |ours - dense solve| = {dense_error:.2e}")
    print(
        f"ours with GV (mlpg_gv):        {gv_s * 1e3:.3f} ms   {gv_s / ours_s:.1f}x plain MLPG; median variance "
        f"reached {100 * gv_reached:.1f}% of its target"
    )
    if peer:
        print(
            f"nnmnkwii mlpg:                 {peer['seconds'] * 1e3:.3f} ms   ratio ours/nnmnkwii = "
            f"{ours_s / peer['seconds']:.2f}"
        )
        print(
            f"max |ours - nnmnkwii| away from the two edge frames: {interior:.2e} (the edges differ: HTS drops "
            "the delta rows whose window leaves the sequence)"
        )
    else:
        print("nnmnkwii failed:", result.stderr[-1500:])


if __name__ == "__main__":
    main()
