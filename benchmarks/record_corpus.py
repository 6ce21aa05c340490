"""How long the default actor takes to record a corpus, on one core.

    .venv/bin/python benchmarks/record_corpus.py [--sentences-per-emotion 10] [--size 256] [--fps 25]
                                                 [--speech festival|espeak]

Runs ``python -m synthesis record-corpus`` under ``taskset -c 0`` (the encoder child inherits the
affinity, so everything shares one core) into a temporary directory, and prints the wall time,
the frame count and the throughput. Target (issue 3): 6 emotions x 10 sentences in under 2 minutes.
"""

from __future__ import annotations

import argparse
import datetime
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from machine import describe, one_core_prefix, speed_note

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sentences-per-emotion", type=int, default=10)
    parser.add_argument("--size", type=int, default=256)
    parser.add_argument("--fps", type=float, default=25)
    parser.add_argument("--speech", choices=("festival", "espeak"), default="festival")
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    pin = one_core_prefix()
    times = []
    with tempfile.TemporaryDirectory() as scratch:
        for repeat in range(args.repeats):
            out = Path(scratch) / f"corpus{repeat}"
            command = [
                *pin,
                sys.executable,
                "-m",
                "synthesis",
                "record-corpus",
                str(out),
                "--sentences-per-emotion",
                str(args.sentences_per_emotion),
                "--size",
                str(args.size),
                "--fps",
                str(args.fps),
                "--speech",
                args.speech,
            ]
            start = time.perf_counter()
            subprocess.run(command, cwd=ROOT, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            times.append(time.perf_counter() - start)
            corpus = json.loads((out / "corpus.json").read_text())
    frames = sum(c["frames"] for c in corpus["clips"])
    best = min(times)
    print(f"date: {datetime.date.today()}  machine: {describe()}")
    print(speed_note())
    shown = [*pin, "python", "-m", "synthesis", "record-corpus", "OUT", *command[len(pin) + 5 :]]
    print(f"command: {' '.join(shown)}")
    print(f"clips: {len(corpus['clips'])}  frames: {frames}  ({frames / args.fps:.0f} s of video)")
    print(
        f"wall time: best {best:.1f} s of {args.repeats} ({', '.join(f'{t:.1f}' for t in times)})"
        f"  throughput: {frames / best:.0f} frames/s on {'one core' if pin else 'all cores'}"
    )


if __name__ == "__main__":
    main()
