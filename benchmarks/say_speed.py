"""How long ``say`` takes for a 10-second sentence at 256x256, beyond start-up (issue 5).

    .venv/bin/python benchmarks/say_speed.py [--voice var/voices/default] [--repeats 20]

Start-up (imports, loading the voice) is timed separately; the figure that counts is the time from
text to a finished MP4 (front-end, CAT-HMM generation, MLPG, rendering, H.264/AAC encoding and
muxing) for a sentence of about 10 seconds. Target: under 0.5 s (real-time factor <= 0.05).
"""

from __future__ import annotations

import argparse
import datetime
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
# As ``python -m synthesis say`` does: one BLAS thread (see synthesis/__main__.py).
import os  # noqa: E402

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

# The reference workload's time on a quiet hour of this machine: the top of the 0.040-0.056 s that
# the issues quote (issue 18). On a slower hour the real-time factor is also given scaled by
# QUIET_REFERENCE / reference, an approximation (the workload is single-threaded, `say` uses both
# cores and ffmpeg), printed beside the measured figure, never instead of it.
QUIET_REFERENCE_SECONDS = 0.056

TEXT = (
    "The old lighthouse keeper climbed the winding stairs every evening, lit the great lamp, and watched the "
    "ships pass safely through the narrow channel until the morning light returned over the quiet harbour."
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--voice", type=Path, default=ROOT / "var" / "voices" / "default")
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument(
        "--speech", choices=("model", "festival", "espeak"), help="who speaks (default: the voice's own speech)"
    )
    args = parser.parse_args()
    start = time.perf_counter()
    from machine import describe, reference_seconds

    from synthesis.frontend import festival
    from synthesis.output import write_synthesis
    from synthesis.voice import Synthesizer, default_engine

    synthesizer = Synthesizer(args.voice)
    startup = time.perf_counter() - start
    times, stages = [], []
    with tempfile.TemporaryDirectory() as scratch:
        for i in range(args.repeats + 1):
            # A user's sentence is new to festival: nothing of the last run's speech is reused.
            festival._recent.clear()
            t0 = time.perf_counter()
            result = synthesizer.synthesize(TEXT, {"happy": 1.0}, engine=args.speech)
            t1 = time.perf_counter()
            write_synthesis(result, Path(scratch) / f"out{i}.mp4", "av")
            t2 = time.perf_counter()
            if i:  # the first run warms caches
                times.append(t2 - t0)
                stages.append((t1 - t0, t2 - t1))
    seconds = result.n_frames / result.fps
    best, median = min(times), sorted(times)[len(times) // 2]
    generate, render = stages[times.index(best)]
    print(
        f"date: {datetime.date.today()}  machine: {describe()}  voice: {args.voice} ({synthesizer.voice.aam.kind} AAM, "
        f"speech by {args.speech or default_engine(synthesizer.voice)})"
    )
    reference = reference_seconds()
    print(f"start-up (imports + loading the voice): {startup:.2f} s; reference workload {reference:.3f} s")
    print(f"sentence: {seconds:.1f} s, {result.n_frames} frames at 256x256, {result.fps:g} fps")
    print(
        f"text -> MP4: best {best:.3f} s of {args.repeats}, median {median:.3f} s (best run: generation "
        f"{generate:.3f} s, render + encode {render:.3f} s); real-time factor {best / seconds:.3f}"
    )
    if reference > QUIET_REFERENCE_SECONDS:
        print(
            f"a slow hour (reference {reference:.3f} s against {QUIET_REFERENCE_SECONDS} s): real-time factor scaled "
            f"to the quiet machine {best / seconds * QUIET_REFERENCE_SECONDS / reference:.3f}"
        )


if __name__ == "__main__":
    main()
