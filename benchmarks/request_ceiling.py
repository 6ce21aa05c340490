"""The most requests per second this machine serves through the site's stack (issue 9's ceiling).

    .venv/bin/python benchmarks/request_ceiling.py --database postgres --connections 200 --seconds 15

The same gunicorn, database and asyncio client as crowd_load.py, but every request is
``GET /healthz``: the whole middleware stack and one ``SELECT 1``, with none of the participant
API's work. No API request costs less, so what this sustains bounds what the participant API can
(one answer is two API requests: ``next`` and ``responses``). The client runs on the same two
cores, as in crowd_load.py.
"""

from __future__ import annotations

import argparse
import asyncio
import datetime as dt
import os
import signal
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from crowd_load import Connection, balanced_connections, database_url, free_port, migrate, percentile, start_server


async def hammer(port: int, connections: int, seconds: float) -> tuple[int, list[float], int]:
    deadline = time.perf_counter() + seconds
    latencies: list[float] = []
    failures = 0

    async def client():
        nonlocal failures
        connection = Connection(port)
        try:
            while time.perf_counter() < deadline:
                t0 = time.perf_counter()
                try:
                    status, _ = await connection.request("GET", "/healthz")
                except ConnectionError:
                    failures += 1
                    continue
                if status == 200:
                    latencies.append(time.perf_counter() - t0)
                else:
                    failures += 1
        finally:
            connection.close()

    await asyncio.gather(*(client() for _ in range(connections)))
    return len(latencies), latencies, failures


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--database", choices=["postgres", "sqlite"], default="postgres")
    parser.add_argument("--connections", type=int, default=200)
    parser.add_argument("--seconds", type=float, default=15)
    parser.add_argument("--workers", type=int, default=3)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    from machine import describe, speed_note

    speed = speed_note()  # before the run: the load would slow it

    url = database_url(args.database)
    migrate(url)
    port = free_port()
    server = start_server(url, port, args.workers, args.threads, balanced_connections(args.connections, args.workers))
    try:
        count, latencies, failures = asyncio.run(hammer(port, args.connections, args.seconds))
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(timeout=30)
    print(
        f"date: {dt.date.today()}  machine: {describe()} ({speed})  database: {args.database}  gunicorn: {args.workers} workers x {args.threads} threads"
    )
    print(
        f"GET /healthz from {args.connections} connections for {args.seconds:g} s: {count / args.seconds:.0f} "
        f"requests/s, p50 {percentile(latencies, 0.5):.0f} ms, p95 {percentile(latencies, 0.95):.0f} ms, "
        f"{failures} failed"
    )


if __name__ == "__main__":
    main()
