"""Rate limits on session starts: per client address and per study, in fixed windows.

Anyone can start sessions with made-up ids, and each start reserves items: fourteen starts in a
second once made a study answer ``study_full`` to real participants for the whole reservation
time-out. The counters are rows of the database (``StartWindow``), one atomic upsert per limit
and start, so every worker and every process sees the same counts. Limits are
``EVALSITE_STARTS_PER_ADDRESS`` and ``EVALSITE_STARTS_PER_STUDY`` (settings.py: each read from
the environment as ``"N/SECONDS"``, ``"0"`` for none); docs/reliability.md gives the numbers a
real study needs.
"""

from __future__ import annotations

import datetime as dt
import functools

from django.conf import settings
from django.db import connection

from evalsite.core.errors import ApiError
from evalsite.core.keyed import site_digest
from evalsite.participation.models import StartWindow


class TooManyRequests(ApiError):
    status = 429
    code = "rate_limited"


def client_address(request) -> str:
    """The client's address: ``REMOTE_ADDR``, or behind a proxy the header the settings name
    (its first entry: the address the proxy saw)."""
    header = settings.EVALSITE_CLIENT_ADDRESS_HEADER
    forwarded = request.META.get(header, "") if header else ""
    return forwarded.split(",")[0].strip() or request.META.get("REMOTE_ADDR", "")


def check_start(request, study_id: int, now: dt.datetime) -> None:
    """Count this start against its address's and its study's limits; ``TooManyRequests`` (with
    ``Retry-After``) once either is over. Addresses are kept only as a keyed hash."""
    address = site_digest(client_address(request)).hex()
    for key, limit in (
        (f"address:{address[:32]}", settings.EVALSITE_STARTS_PER_ADDRESS),
        (f"study:{study_id}", settings.EVALSITE_STARTS_PER_STUDY),
    ):
        if limit is None:
            continue
        allowed, seconds = limit
        window = _bucket(now, seconds)
        if _count(key, window, now) > allowed:
            wait = (window + 1) * seconds - int(now.timestamp())
            what = "this address" if key.startswith("address") else "this study"
            raise TooManyRequests(
                f"too many session starts from {what}: at most {allowed} in {seconds} s; try again in {wait} s",
                headers={"Retry-After": str(max(1, wait))},
            )


@functools.cache
def _upsert() -> str:
    table = connection.ops.quote_name(StartWindow._meta.db_table)
    return (
        f"INSERT INTO {table} (name, bucket, count) VALUES (%s, %s, 1) "
        f"ON CONFLICT (name, bucket) DO UPDATE SET count = {table}.count + 1 RETURNING count"
    )


def _bucket(now: dt.datetime, seconds: int) -> int:
    """The fixed window of ``seconds`` that ``now`` falls in."""
    return int(now.timestamp()) // seconds


def _count(key: str, window: int, now: dt.datetime) -> int:
    """This window's count for ``key``, this start included (one atomic statement). The first
    start of a window clears the key's older windows, and the first of a study's window every
    address's past windows too: an address that never comes back leaves no row for long."""
    with connection.cursor() as cursor:
        cursor.execute(_upsert(), [key, window])
        (count,) = cursor.fetchone()
    if count == 1:
        StartWindow.objects.filter(name=key, bucket__lt=window).delete()
        if key.startswith("study:") and settings.EVALSITE_STARTS_PER_ADDRESS is not None:
            current = _bucket(now, settings.EVALSITE_STARTS_PER_ADDRESS[1])
            StartWindow.objects.filter(name__startswith="address:", bucket__lt=current).delete()
    return count


def check_provisional(study, now: dt.datetime) -> None:
    """Refuse a new session while the study already holds ``EVALSITE_PROVISIONAL_SESSIONS_PER_STUDY``
    sessions that never loaded an item (their places provisional: Session.first_served): a burst
    of scripted starts from many addresses then holds at most that many sessions' places, for
    at most the provisional time. Real participants load their first item within a second of
    starting, so they are rarely counted here."""
    from evalsite.participation import assignment
    from evalsite.participation.models import Session

    cap = settings.EVALSITE_PROVISIONAL_SESSIONS_PER_STUDY
    seconds = assignment.provisional_seconds(study)
    since = now - dt.timedelta(seconds=seconds)
    held = Session.objects.filter(
        study=study, status=Session.Status.ACTIVE, first_served__isnull=True, last_seen__gt=since
    )[:cap].count()
    if held >= cap:
        raise TooManyRequests(
            f"{held} participants are starting this study right now; try again in a few seconds",
            headers={"Retry-After": str(max(1, seconds // 4))},
        )
