"""A one-line description of this machine for benchmark records."""

from __future__ import annotations

import os
import platform


def describe() -> str:
    cpu = "unknown CPU"
    try:
        with open("/proc/cpuinfo") as handle:
            for line in handle:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    memory = ""
    try:
        with open("/proc/meminfo") as handle:
            kib = int(handle.readline().split()[1])
            memory = f", {kib / 2**20:.0f} GiB"
    except (OSError, ValueError, IndexError):
        pass
    return f"{cpu}, {os.cpu_count()} cores{memory}, Python {platform.python_version()}, {platform.system()}"


SINGLE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
PINNED_FLAG = "VTTS_BENCHMARK_PINNED"


def one_core_prefix() -> list[str]:
    """``taskset -c 0`` where taskset exists: children inherit the affinity."""
    import shutil

    return ["taskset", "-c", "0"] if shutil.which("taskset") else []


def rerun_on_one_core() -> None:
    """Re-execute this script on one core with one BLAS thread, unless it already runs so.

    BLAS reads its thread count when NumPy loads, so the limit must be in place before the
    benchmark's imports: hence a fresh process rather than a setting.
    """
    import subprocess
    import sys

    if os.environ.get(PINNED_FLAG) == "1":
        return
    env = {**os.environ, **SINGLE_THREAD, PINNED_FLAG: "1"}
    sys.exit(subprocess.run([*one_core_prefix(), sys.executable, *sys.argv], env=env).returncode)


def reference_seconds(repeats: int = 3) -> float:
    """Best time of a fixed single-threaded workload (interpreted loop, small matrix products).

    This machine's speed swings by about 30% within minutes (a shared virtual machine); printed
    beside a benchmark, it tells a slow hour from a slow change.
    """
    import time

    import numpy as np

    matrix = np.random.default_rng(0).random((200, 200))
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        for _ in range(100):
            matrix @ matrix
        total = 0
        for i in range(500_000):
            total += i
        best = min(best, time.perf_counter() - start)
    return best


def _loop_seconds(repeats: int = 3) -> float:
    """Best time of a fixed interpreted loop (no BLAS, whose threads would fight each other when
    several of these run at once)."""
    import time

    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        total = 0
        for i in range(2_000_000):
            total += i
        best = min(best, time.perf_counter() - start)
    return best


def parallel_reference_seconds(repeats: int = 3) -> tuple[float, float]:
    """The interpreted loop alone, and on every core at once (the slowest core's time).

    The single-core figure can stay the same while a neighbour on the host takes one of the
    cores: a benchmark that uses both (the crowd runs) then slows by a third with no change of its
    own. The second figure tells that apart.
    """
    from concurrent.futures import ProcessPoolExecutor

    cores = os.cpu_count() or 1
    alone = _loop_seconds(repeats)
    with ProcessPoolExecutor(cores) as pool:
        return alone, max(pool.map(_loop_seconds, [repeats] * cores))


def speed_note() -> str:
    """The reference timings, for a benchmark's header line."""
    alone, together = parallel_reference_seconds()
    return (
        f"reference workload {reference_seconds():.3f} s; loop {alone:.3f} s alone, "
        f"{together:.3f} s on every core at once"
    )
