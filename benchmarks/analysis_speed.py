"""How long the analysis of a study with a million stored responses takes (issues 8 and 23).

    .venv/bin/python benchmarks/analysis_speed.py [--responses 1000000] [--kind emotion|preference|realism]
        [--database-url postgres://...]

Builds a scratch database (SQLite under var/bench/ by default, or the PostgreSQL database of
``--database-url``; reused when it already has the responses), fills one study with N responses
by raw inserts (50 per participant), then times ``results_build`` — loading the responses and
every statistic of the results page, confidence sequences included — end to end, and a second
request through the results cache. Target: under 5 s for 1,000,000 responses.
"""

from __future__ import annotations

import argparse
import datetime as dt
import os
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

EMOTIONS = ["neutral", "tender", "angry", "afraid", "happy", "sad"]


def setup(database_url: str) -> None:
    os.environ["DATABASE_URL"] = database_url
    os.environ.setdefault("DJANGO_SETTINGS_MODULE", "evalsite.settings")
    os.environ.setdefault("DJANGO_SECRET_KEY", "benchmark-only-" + "x" * 40)
    import django

    django.setup()
    from django.core.management import call_command

    call_command("migrate", verbosity=0)


def build(kind: str, n_responses: int, per_participant: int = 50):
    import numpy as np
    from django.db import connection, transaction

    from evalsite.participation.models import Assignment, Response, Session
    from evalsite.studies.models import Item, Study
    from tests.evalsite.factories import bare_stimuli, create_study

    slug = f"bench-{kind}-{n_responses}"
    study = Study.objects.filter(slug=slug).first()
    if study is not None and Response.objects.filter(assignment__item__study=study).count() == n_responses:
        return study
    rng = np.random.default_rng(0)
    sentences = [f"b{i:02d}" for i in range(10)]
    if kind == "preference":
        systems = ["base", "decomp", "regions", "full", "original"]
        bare_stimuli(systems=systems, sentences=sentences, emotions=EMOTIONS, modalities=["video"])
        study = create_study(
            slug=slug, kind=kind, systems=systems, sentences=sentences, emotions=EMOTIONS, conditions=["video"]
        )
        choices = ["first", "second", "none"]
    elif kind == "realism":
        systems = ["base", "full", "original"]
        bare_stimuli(systems=systems, sentences=sentences, emotions=["neutral"])
        study = create_study(slug=slug, kind=kind, systems=systems, sentences=sentences, emotions=["neutral"])
        choices = ["1", "2", "3", "4", "5"]
    else:
        bare_stimuli(systems=["full"], sentences=sentences, emotions=EMOTIONS, modalities=["av", "video", "audio"])
        study = create_study(
            slug=slug,
            kind=kind,
            systems=["full"],
            sentences=sentences,
            emotions=EMOTIONS,
            conditions=["av", "video", "audio"],
        )
        choices = EMOTIONS
    items = list(Item.objects.filter(study=study, role=Item.Role.TEST).values_list("id", flat=True))
    per_participant = min(per_participant, len(items))  # an item once per participant
    n_sessions = -(-n_responses // per_participant)
    now = dt.datetime(2026, 12, 1, tzinfo=dt.UTC).isoformat()
    with transaction.atomic(), connection.cursor() as cursor:
        cursor.executemany(
            f"INSERT INTO {Session._meta.db_table} (study_id, token, participant_id, platform, status, seed, user_agent, started, last_seen) VALUES (%s, %s, %s, '{{}}', 'completed', %s, '', %s, %s)",
            [(study.pk, f"{slug}-{k}", f"p{k}", k, now, now) for k in range(n_sessions)],
        )
        first_session = Session.objects.filter(study=study).order_by("id").values_list("id", flat=True).first()
        rows, answers = [], rng.integers(0, len(choices), n_responses)
        for r in range(n_responses):
            k, position = divmod(r, per_participant)
            rows.append((first_session + k, items[(k * 7 + position) % len(items)], position, bool(r % 2), now, now))
        cursor.executemany(
            f"INSERT INTO {Assignment._meta.db_table} (session_id, item_id, position, swapped, served, answered, withdrawn) VALUES (%s, %s, %s, %s, %s, %s, FALSE)",
            rows,
        )
        first_assignment = (
            Assignment.objects.filter(session__study=study).order_by("id").values_list("id", flat=True).first()
        )
        cursor.executemany(
            f"INSERT INTO {Response._meta.db_table} (assignment_id, study_id, session_id, item_id, swapped, answer, canonical, response_ms, played, created) VALUES (%s, %s, %s, %s, %s, %s, %s, 3000, '{{}}', %s)",
            [
                (first_assignment + r, study.pk, row[0], row[1], row[3], choices[a], choices[a], now)
                for r, (row, a) in enumerate(zip(rows, answers, strict=True))
            ],
        )
    return study


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--responses", type=int, default=1_000_000)
    parser.add_argument("--kind", choices=["emotion", "preference", "realism"], default="emotion")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--database-url", help="a PostgreSQL database to fill (default: SQLite under var/bench/)")
    parser.add_argument("--export", action="store_true", help="also stream responses.csv: first piece and whole")
    args = parser.parse_args()
    database = ROOT / "var" / "bench" / "analysis.sqlite3"
    database.parent.mkdir(parents=True, exist_ok=True)
    setup(args.database_url or f"sqlite:///{database}")
    from django.db import connection
    from machine import describe

    from evalsite.analysis.cache import cached_results
    from evalsite.analysis.results import results_build
    from evalsite.analysis.table import Filters, load_table

    t0 = time.perf_counter()
    study = build(args.kind, args.responses)
    built = time.perf_counter() - t0
    times, loads = [], []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        table = load_table(study)
        loads.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        result = results_build(study)
        times.append(time.perf_counter() - t0)
    assert result["n_responses"] == args.responses, result["n_responses"]
    cached_results(study, Filters())  # stored ...
    t0 = time.perf_counter()
    cached_results(study, Filters())  # ... and read back, as every later page view does
    cached = time.perf_counter() - t0
    print(f"date: {dt.date.today()}  machine: {describe()}  database: {connection.vendor}")
    print(f"{args.kind} study, {args.responses:,} responses ({table.n:,} loaded); database built in {built:.1f} s")
    print(
        f"load only: best {min(loads):.2f} s; results_build (load + every statistic): best {min(times):.2f} s of "
        f"{args.repeats}; from the results cache: {cached * 1000:.0f} ms"
    )
    if args.export:
        from evalsite.analysis.export import responses_csv_chunks

        t0 = time.perf_counter()
        pieces = responses_csv_chunks(study, Filters())
        size = len(next(pieces)) + len(next(pieces))  # the preamble, then the first rows
        first = time.perf_counter() - t0
        size += sum(len(piece) for piece in pieces)
        whole = time.perf_counter() - t0
        print(f"responses.csv: first rows after {first * 1000:.0f} ms, all {size / 2**20:.0f} MiB in {whole:.1f} s")


if __name__ == "__main__":
    main()
