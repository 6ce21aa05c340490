"""What Django's per-request connection health check costs, beside the site's back end's (issue 9).

    .venv/bin/python benchmarks/health_check.py

With CONN_HEALTH_CHECKS Django asks each request's reused connection ``SELECT 1``;
``evalsite.core.postgresql`` polls the connection's socket instead (its module says why). Both
checks run here on one live connection to the PostgreSQL server of scripts/ensure-postgres, and
the wall time and this process's CPU per check are printed side by side.
"""

from __future__ import annotations

import datetime as dt
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))


def main(checks: int = 5000) -> None:
    from machine import describe, speed_note

    speed = speed_note()
    url = subprocess.run([str(ROOT / "scripts" / "ensure-postgres")], capture_output=True, text=True, check=True)
    os.environ.update(
        DATABASE_URL=url.stdout.strip(),
        DJANGO_HTTPS="0",
        DJANGO_SECRET_KEY="health-" + "k" * 50,
        DJANGO_SETTINGS_MODULE="evalsite.settings",
    )
    import django

    django.setup()
    from django.db import DEFAULT_DB_ALIAS, connections
    from django.db.backends.postgresql.base import DatabaseWrapper

    db = connections[DEFAULT_DB_ALIAS]
    db.ensure_connection()
    print(f"date: {dt.date.today()}  machine: {describe()} ({speed})  {checks} checks each")
    for name, check in (("Django's SELECT 1", lambda: DatabaseWrapper.is_usable(db)), ("socket poll", db.is_usable)):
        for _ in range(200):
            assert check()
        wall, cpu = time.perf_counter(), time.process_time()
        for _ in range(checks):
            check()
        wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
        print(f"  {name:18s} {wall / checks * 1e6:7.1f} us wall  {cpu / checks * 1e6:7.1f} us CPU per check")


if __name__ == "__main__":
    main()
