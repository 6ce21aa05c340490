"""A crowd on loopback: N concurrent participants through the participant API under gunicorn (issue 9).

    .venv/bin/python benchmarks/crowd_load.py --database postgres --participants 200 --seconds 30
    .venv/bin/python benchmarks/crowd_load.py --database sqlite --participants 200 --seconds 30
    .venv/bin/python benchmarks/crowd_load.py --database postgres --kill-server-at 10    # faults
    .venv/bin/python benchmarks/crowd_load.py --database postgres --restart-database-at 10
    .venv/bin/python benchmarks/crowd_load.py --database postgres --think 5     # raters who watch first

Starts its own database (PostgreSQL from scripts/ensure-postgres, or an SQLite file under var/bench),
a study of 0-second-minimum clips (so that must-watch does not throttle the bots), and gunicorn on a
free port; then runs N participants as asyncio tasks over keep-alive HTTP/1.1 connections: start a
session, then next, then responses until done (each 201 carries the next item, as the page uses
it), then complete; each finished participant is replaced by a new one until the time is up.
Afterwards it checks, in the database, that every response that got a 201 is stored exactly once,
that no response exists that did not get a 201, and that no item has more complete ratings than
its target.

With --kill-server-at T it sends SIGKILL to gunicorn (master and workers) at T seconds and starts
it again; with --restart-database-at T it restarts PostgreSQL. With --think T each bot spends
0.5-1.5 T seconds on an item before answering, as a rater watching a clip does; without it they
answer at once (the stress test). --ramp R spreads the first arrivals evenly over R seconds (with
--think, by default one session's length, 10 T: the crowd is then at every point of its sessions,
as in a running study, rather than starting and finishing all at once); the figures after the
ramp are reported on their own, and --timeline S prints them for every S seconds. Bots whose
request failed retry it (the API is idempotent where it must be: a second answer is a 409, a
second session start resumes).
"""

from __future__ import annotations

import argparse
import asyncio
import datetime as dt
import json
import os
import random
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))
BIN = ROOT / ".venv" / "bin"
ITEMS_PER_PARTICIPANT = 10


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def database_url(kind: str) -> str:
    if kind == "postgres":
        base = subprocess.run(
            [str(ROOT / "scripts" / "ensure-postgres")], capture_output=True, text=True, check=True
        ).stdout.strip()
        admin = base
        name = "vtts_load"
        subprocess.run(
            ["psql", admin, "-qc", f"DROP DATABASE IF EXISTS {name} WITH (FORCE)"], check=True, capture_output=True
        )
        subprocess.run(["psql", admin, "-qc", f"CREATE DATABASE {name}"], check=True, capture_output=True)
        return base.rsplit("/", 1)[0] + f"/{name}?conn_max_age=60&connect_timeout=3"
    path = ROOT / "var" / "bench" / "load.sqlite3"
    path.parent.mkdir(parents=True, exist_ok=True)
    for suffix in ("", "-wal", "-shm"):
        Path(str(path) + suffix).unlink(missing_ok=True)
    return f"sqlite:///{path}"


def environment(url: str) -> dict:
    return {
        **os.environ,
        "DATABASE_URL": url,
        "DJANGO_HTTPS": "0",
        "DJANGO_SECRET_KEY": "load-" + "k" * 50,
        "DJANGO_SETTINGS_MODULE": "evalsite.settings",
        "DJANGO_LOG_LEVEL": "ERROR",
        # Every bot comes from loopback; the limits are measured on their own (tests).
        "EVALSITE_STARTS_PER_ADDRESS": "0",
        "EVALSITE_STARTS_PER_STUDY": "0",
    }


def migrate(url: str) -> None:
    """Bring the database at ``url`` to the current schema, in a child process."""
    subprocess.run([str(BIN / "python"), "manage.py", "migrate", "-v0"], cwd=ROOT, env=environment(url), check=True)


def prepare(url: str, items: int, ratings: int, kind: str = "realism") -> str:
    """Migrate and create the study in a child process (settings are read at start-up): a
    realism study of one system, or a preference study of one pair, with ``items`` items."""
    env = environment(url)
    migrate(url)
    systems = ["full"] if kind == "realism" else ["base", "full"]
    code = f"""
import django; django.setup()
from tests.evalsite.factories import bare_stimuli, create_study
from evalsite.studies.models import Stimulus
sentences = [f"l{{i:03d}}" for i in range({items})]
bare_stimuli(systems={systems!r}, sentences=sentences, emotions=["happy"])
Stimulus.objects.update(duration=0.0)
create_study(slug="load", kind={kind!r}, systems={systems!r}, sentences=sentences, emotions=["happy"], ratings_per_item={ratings}, items_per_participant={ITEMS_PER_PARTICIPANT}, reservation_timeout=600)
"""
    subprocess.run([str(BIN / "python"), "-c", code], cwd=ROOT, env=env, check=True)
    return "load"


def staff_cookie(url: str) -> str:
    """A signed-in staff session for the results page (created in a child process)."""
    code = """
import django; django.setup()
from django.contrib.auth import get_user_model
from django.contrib.sessions.backends.db import SessionStore
user, _ = get_user_model().objects.get_or_create(username="load-analyst", defaults={"is_staff": True})
store = SessionStore()
store["_auth_user_id"], store["_auth_user_backend"] = str(user.pk), "django.contrib.auth.backends.ModelBackend"
store["_auth_user_hash"] = user.get_session_auth_hash()
store.create()
print(store.session_key)
"""
    result = subprocess.run([str(BIN / "python"), "-c", code], cwd=ROOT, env=environment(url), check=True, capture_output=True, text=True)  # fmt: skip
    return result.stdout.strip().splitlines()[-1]


async def poll_results(port: int, slug: str, cookie: str, every: float, seconds: float, stats: Stats) -> None:
    """An analyst reloading the study's results page every ``every`` seconds during the run."""
    stats.latency.setdefault("results", [])
    stats.when.setdefault("results", [])
    deadline = time.perf_counter() + seconds
    while time.perf_counter() < deadline:
        t0 = time.perf_counter()
        reader, writer = await asyncio.open_connection("127.0.0.1", port)
        writer.write(f"GET /studies/{slug}/results/ HTTP/1.1\r\nHost: 127.0.0.1\r\nCookie: sessionid={cookie}\r\nConnection: close\r\n\r\n".encode())  # fmt: skip
        await writer.drain()
        status = int((await reader.readline()).split()[1])
        await reader.read()  # the page, to its end
        writer.close()
        stats.latency["results"].append(time.perf_counter() - t0)
        stats.when["results"].append(t0)
        if status != 200:
            stats.error(f"results page {status}")
        await asyncio.sleep(every)


def start_server(url: str, port: int, workers: int, threads: int = 2, connections: int = 1000) -> subprocess.Popen:
    """gunicorn with gthread workers; each takes at most ``connections`` keep-alive clients.

    Without that cap one worker accepts nearly every connection of a crowd that arrives at once
    and serves it on one core while the others idle (seen with top: one worker at 94% CPU, the
    site's CPU a third idle), and throughput depends on which worker won the first second.
    """
    command = [str(BIN / "gunicorn"), "evalsite.wsgi", "--preload", "--bind", f"127.0.0.1:{port}", "--workers", str(workers), "--worker-class", "gthread", "--threads", str(threads), "--worker-connections", str(connections), "--log-level", "warning", "--backlog", "2048"]  # fmt: skip
    process = subprocess.Popen(command, cwd=ROOT, env=environment(url), start_new_session=True)
    for _ in range(200):
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=0.2):
                return process
        except OSError:
            time.sleep(0.05)
    raise RuntimeError("gunicorn did not start")


def balanced_connections(clients: int, workers: int) -> int:
    """A per-worker connection cap that spreads ``clients`` over the workers, with 10% to spare."""
    return max(1, -(-clients * 11 // (10 * workers)))


class Connection:
    """A keep-alive HTTP/1.1 connection; reconnects when the server went away."""

    def __init__(self, port: int):
        self.port, self.reader, self.writer = port, None, None

    async def request(self, method: str, path: str, body: dict | None = None) -> tuple[int, dict]:
        try:
            return await asyncio.wait_for(self._request(method, path, body), timeout=15)
        except TimeoutError:
            self.close()
            raise ConnectionError("no answer within 15 s") from None

    async def _request(self, method: str, path: str, body: dict | None = None) -> tuple[int, dict]:
        payload = b"" if body is None else json.dumps(body).encode()
        head = f"{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Type: application/json\r\nContent-Length: {len(payload)}\r\n\r\n"
        for _attempt in range(2):
            try:
                if self.writer is None:
                    self.reader, self.writer = await asyncio.open_connection("127.0.0.1", self.port)
                self.writer.write(head.encode() + payload)
                await self.writer.drain()
                status_line = await self.reader.readline()
                if not status_line:
                    raise ConnectionError("closed")
                status = int(status_line.split()[1])
                length, close = 0, False
                while (line := await self.reader.readline()) not in (b"\r\n", b""):
                    name, _, value = line.decode().partition(":")
                    if name.lower() == "content-length":
                        length = int(value)
                    if name.lower() == "connection" and "close" in value.lower():
                        close = True
                data = await self.reader.readexactly(length) if length else b""
                if close:
                    self.close()
                return status, json.loads(data) if data else {}
            except (ConnectionError, OSError, asyncio.IncompleteReadError, ValueError):
                self.close()
        raise ConnectionError("request failed twice")

    def close(self):
        if self.writer is not None:
            self.writer.close()
        self.reader = self.writer = None


class Stats:
    def __init__(self):
        self.latency = {"sessions": [], "next": [], "responses": [], "complete": []}
        self.when = {kind: [] for kind in self.latency}  # when each request started (perf_counter)
        self.accepted: set[tuple[str, int]] = set()
        self.errors: dict[str, int] = {}
        self.completed = 0
        self.full = False
        self.start = 0.0

    def error(self, what: str):
        self.errors[what] = self.errors.get(what, 0) + 1


async def timed(stats: Stats, kind: str, call):
    t0 = time.perf_counter()
    result = await call
    stats.latency[kind].append(time.perf_counter() - t0)
    stats.when[kind].append(t0)
    return result


async def answer_with_retries(connection: Connection, stats: Stats, token: str, answer: dict) -> tuple[int, dict]:
    """POST the answer as the participant page does: a lost connection or a 503 is repeated,
    with back-off, for up to about 16 s (a repeat of a stored answer gets 409 already_answered)."""
    path = f"/api/v1/sessions/{token}/responses"
    for attempt in range(7):
        try:
            status, body = await timed(stats, "responses", connection.request("POST", path, answer))
        except ConnectionError:
            if attempt == 6:
                raise
            stats.error("connection")
            status, body = 0, {}
        if status not in (0, 503):
            return status, body
        if status == 503:
            stats.error("responses 503")
        await asyncio.sleep(min(0.25 * 2**attempt, 8))
    return status, body


async def participant(number: int, port: int, slug: str, stats: Stats, deadline: float, think: float = 0.0):
    connection = Connection(port)
    pid = f"bot-{number}"
    try:
        while time.perf_counter() < deadline:
            try:
                status, body = await timed(
                    stats,
                    "sessions",
                    connection.request(
                        "POST",
                        f"/api/v1/studies/{slug}/sessions",
                        # The bot's browser key: a retried start resumes its own session.
                        {"participant_id": pid, "consent": True, "browser_key": f"key-{pid}"},
                    ),
                )
            except ConnectionError:
                stats.error("connection")
                await asyncio.sleep(0.2)
                continue
            if status == 409 and body.get("error") == "study_full":
                stats.full = True
                return
            if status not in (200, 201):
                stats.error(f"sessions {status}")
                await asyncio.sleep(0.2)
                continue
            token = body["session"]
            break
        else:
            return
        shown = None  # what next answered, or the answer's 201 carried as "next"
        while time.perf_counter() < deadline:
            try:
                if shown is None:
                    status, body = await timed(
                        stats, "next", connection.request("GET", f"/api/v1/sessions/{token}/next")
                    )
                    if status != 200:
                        stats.error(f"next {status}")
                        await asyncio.sleep(0.5)
                        continue
                    shown = body
                body, shown = shown, None
                if body["item"] is None:
                    status, _ = await timed(
                        stats, "complete", connection.request("POST", f"/api/v1/sessions/{token}/complete", {})
                    )
                    stats.completed += status == 200
                    return
                item = body["item"]
                if think:  # watching the clip and choosing: a random 0.5-1.5 times --think
                    await asyncio.sleep(think * random.uniform(0.5, 1.5))
                answer = {
                    "item": item["id"],
                    "answer": random.choice(item["choices"])["value"],
                    "response_ms": 1500,
                    "played": {s["slot"]: s["duration"] for s in item["stimuli"]},
                }
                status, body = await answer_with_retries(connection, stats, token, answer)
                if status == 201 or (status == 409 and body.get("error") == "already_answered"):
                    # A 409 "already answered" follows a retry whose first attempt was stored.
                    stats.accepted.add((token, item["id"]))
                    shown = body.get("next")  # a 201 carries the next item, as the page uses it
                elif status not in (409, 503):  # 409 reservation_expired: its place went elsewhere
                    stats.error(f"responses {status}")
            except ConnectionError:
                stats.error("connection")
                await asyncio.sleep(0.2)
    finally:
        connection.close()


async def crowd(
    port: int, slug: str, n: int, seconds: float, stats: Stats, faults, think: float = 0.0, ramp: float = 0.0
) -> float:
    start = stats.start = time.perf_counter()
    deadline = start + seconds
    counter = iter(range(10**9))

    async def slot():
        await asyncio.sleep(random.uniform(0, ramp))
        while time.perf_counter() < deadline and not stats.full:
            await participant(next(counter), port, slug, stats, deadline, think)

    tasks = [asyncio.create_task(slot()) for _ in range(n)]
    if faults is not None:
        tasks.append(asyncio.create_task(faults(start)))
    await asyncio.gather(*tasks)
    return time.perf_counter() - start


def verify(url: str, slug: str, accepted: set) -> dict:
    code = f"""
import django, json; django.setup()
from evalsite.participation.models import Response
from evalsite.studies.models import Item
from django.db.models import Count, Q
rows = list(Response.objects.filter(assignment__item__study__slug="{slug}").values_list("assignment__session__token", "assignment__item_id"))
over = sum(1 for i in Item.objects.filter(study__slug="{slug}").annotate(n=Count("assignments", filter=Q(assignments__answered__isnull=False, assignments__withdrawn=False))) if i.n > i.target_ratings)
print(json.dumps({{"rows": rows, "over_target": over}}))
"""
    out = subprocess.run(
        [str(BIN / "python"), "-c", code], cwd=ROOT, env=environment(url), capture_output=True, text=True, check=True
    )
    data = json.loads(out.stdout.strip().splitlines()[-1])
    stored = [tuple(r) for r in data["rows"]]
    return {
        "stored": len(stored),
        "duplicates": len(stored) - len(set(stored)),
        "lost": len(accepted - set(stored)),
        "unacknowledged": len(set(stored) - accepted),
        "over_target": data["over_target"],
    }


def _latencies(stats: Stats, kind: str, begin: float, end: float = float("inf")) -> list[float]:
    """The latencies of the ``kind`` requests begun in [begin, end) (perf_counter seconds)."""
    return [v for t, v in zip(stats.when[kind], stats.latency[kind], strict=True) if begin <= t < end]


def timeline(stats: Stats, elapsed: float, window: float = 5.0) -> list[str]:
    """Per ``window`` seconds of the run: answers and session starts begun, and the p95 of next
    and responses."""
    lines = []
    for low in range(0, int(elapsed // window) + 1):
        begin, end = stats.start + low * window, stats.start + (low + 1) * window
        chosen = {kind: _latencies(stats, kind, begin, end) for kind in ("sessions", "next", "responses")}
        if chosen["responses"]:
            lines.append(
                f"  {low * window:5.1f}-{(low + 1) * window:<5.1f}s  {len(chosen['responses']) / window:5.0f} answers/s  "
                f"{len(chosen['sessions']) / window:4.0f} starts/s  "
                f"p95 next {percentile(chosen['next'], 0.95):7.1f} ms  responses {percentile(chosen['responses'], 0.95):7.1f} ms"
            )
    return lines


def steady(stats: Stats, ramp: float, elapsed: float) -> str:
    """Answers/s (``responses`` requests begun; the errors line tells whether any was refused) and
    the latencies of next and responses from the end of the ramp to the end of the run."""
    chosen = {kind: _latencies(stats, kind, stats.start + ramp) for kind in ("next", "responses")}
    rate = len(chosen["responses"]) / max(elapsed - ramp, 1e-9)
    return (
        f"  after the {ramp:g} s ramp: {rate:.0f} answers/s; p50/p95/p99 next "
        + "/".join(f"{percentile(chosen['next'], q):.1f}" for q in (0.5, 0.95, 0.99))
        + " ms, responses "
        + "/".join(f"{percentile(chosen['responses'], q):.1f}" for q in (0.5, 0.95, 0.99))
        + " ms"
    )


def percentile(values, q):
    values = sorted(values)
    return values[min(int(q * len(values)), len(values) - 1)] * 1000 if values else float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--database", choices=["postgres", "sqlite"], default="postgres")
    parser.add_argument("--participants", type=int, default=200)
    parser.add_argument("--seconds", type=float, default=30)
    parser.add_argument("--workers", type=int, default=3)
    parser.add_argument("--threads", type=int, default=2, help="threads per gunicorn worker")
    parser.add_argument("--items", type=int, default=2000)
    parser.add_argument("--kind", choices=["realism", "preference"], default="realism", help="the study's task kind")
    parser.add_argument("--ratings", type=int, default=50)
    parser.add_argument(
        "--ramp",
        type=float,
        default=None,
        metavar="SECONDS",
        help="spread the first arrivals over SECONDS (default: one session's length with --think, else 0)",
    )
    parser.add_argument(
        "--timeline", type=float, default=0, metavar="SECONDS", help="answers/s and p95s per SECONDS of the run"
    )
    parser.add_argument(
        "--results-every",
        type=float,
        default=0,
        metavar="SECONDS",
        help="an analyst reloads the results page this often",
    )
    parser.add_argument("--kill-server-at", type=float, default=None)
    parser.add_argument("--restart-database-at", type=float, default=None)
    parser.add_argument(
        "--think",
        type=float,
        default=0.0,
        help="seconds a participant spends on an item before answering (0: answer at once, the stress test)",
    )
    args = parser.parse_args()
    from machine import describe, speed_note

    speed = speed_note()  # before the run: the load would slow it

    ramp = args.think * ITEMS_PER_PARTICIPANT if args.ramp is None else args.ramp
    connections = balanced_connections(args.participants, args.workers)
    url = database_url(args.database)
    slug = prepare(url, args.items, args.ratings, args.kind)
    port = free_port()
    server = {"process": start_server(url, port, args.workers, args.threads, connections)}
    stats = Stats()
    events = []

    async def faults(start):
        if args.kill_server_at is not None:
            await asyncio.sleep(args.kill_server_at)
            os.killpg(server["process"].pid, signal.SIGKILL)
            server["process"].wait()
            events.append(f"SIGKILL to gunicorn at {time.perf_counter() - start:.1f} s")
            server["process"] = await asyncio.to_thread(
                start_server, url, port, args.workers, args.threads, connections
            )
            events.append(f"gunicorn serving again at {time.perf_counter() - start:.1f} s")
        if args.restart_database_at is not None and args.database == "postgres":
            await asyncio.sleep(args.restart_database_at)
            where = [str(ROOT / "scripts" / "ensure-postgres"), "dir"]
            pgdata = Path(subprocess.run(where, capture_output=True, text=True, check=True).stdout.strip())
            pg_ctl = sorted(Path("/usr/lib/postgresql").glob("*/bin/pg_ctl"))[-1]
            # -l: the restarted server must not inherit (and hold open) this process's pipes.
            restart = [str(pg_ctl), "-D", str(pgdata), "-l", str(pgdata / "server.log"), "-m", "fast", "-w", "restart"]
            command = ["runuser", "-u", "postgres", "--", *restart] if os.getuid() == 0 else restart
            await asyncio.to_thread(
                subprocess.run, command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
            )
            events.append(f"PostgreSQL restarted at {time.perf_counter() - start:.1f} s")

    fault_task = faults if (args.kill_server_at is not None or args.restart_database_at is not None) else None
    if args.results_every:
        # The results page is an admin page: its static files' manifest must exist, as after
        # `make serve`'s collectstatic.
        collect = [str(BIN / "python"), "manage.py", "collectstatic", "--noinput", "-v0"]
        subprocess.run(collect, cwd=ROOT, env=environment(url), check=True)
        cookie, plain_faults = staff_cookie(url), fault_task

        async def fault_task(start):  # the analyst beside the faults, if any
            analyst = poll_results(port, slug, cookie, args.results_every, args.seconds, stats)
            await asyncio.gather(analyst, *([plain_faults(start)] if plain_faults else []))

    # The background-job worker, as `make serve` runs it: it recomputes results gone stale.
    worker = None
    if args.results_every:
        command = [str(BIN / "python"), "manage.py", "db_worker", "--interval", "1", "--no-startup-delay"]
        worker = subprocess.Popen(command, cwd=ROOT, env=environment(url), start_new_session=True)
    try:
        elapsed = asyncio.run(crowd(port, slug, args.participants, args.seconds, stats, fault_task, args.think, ramp))
    finally:
        os.killpg(server["process"].pid, signal.SIGTERM)
        server["process"].wait()
        if worker is not None:
            os.killpg(worker.pid, signal.SIGTERM)
            worker.wait()
    check = verify(url, slug, stats.accepted)
    print(
        f"date: {dt.date.today()}  machine: {describe()} ({speed})  database: {args.database}  gunicorn: {args.workers} gthread workers x {args.threads} threads, at most {connections} connections each"
    )
    print(
        f"{args.participants} concurrent participants (think time {args.think:g} s) for {elapsed:.1f} s: {len(stats.accepted)} responses accepted ({len(stats.accepted) / elapsed:.0f}/s), {stats.completed} sessions completed"
    )
    for kind, values in stats.latency.items():
        if values:
            print(
                f"  {kind:9s} n={len(values):6d}  p50 {percentile(values, 0.5):6.1f} ms  p95 {percentile(values, 0.95):6.1f} ms  p99 {percentile(values, 0.99):6.1f} ms"
            )
    if ramp:
        print(steady(stats, ramp, elapsed))
    if args.timeline:
        print("\n".join(timeline(stats, elapsed, args.timeline)))
    print(f"  errors: {stats.errors or 'none'}")
    for event in events:
        print(f"  fault: {event}")
    print(f"  database check: {check}")
    ok = check["lost"] == 0 and check["duplicates"] == 0 and check["unacknowledged"] == 0 and check["over_target"] == 0
    print("  nothing lost or duplicated, no quota exceeded" if ok else "  INTEGRITY PROBLEM")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
