"""The conditions on assignments and sessions that both the ORM and hand-written SQL ask, each
stated once here, as a ``Q`` and as SQL built from the models' own column names.

``rows`` (the participant API's hot paths), ``assignment`` (fills and reservations), ``services``,
the model's partial index and the analysis' loader all take them from here, and a test checks on
SQLite and PostgreSQL that each rule's two forms select the same rows.
"""

from __future__ import annotations

import datetime as dt

from django.apps import apps
from django.db import connection
from django.db.models import Q

# The models are looked up when a rule is built, not imported: the model's own partial index is
# one of the rules' users.


def _column(model: str, name: str, alias: str | None) -> str:
    field = apps.get_model("participation", model)._meta.get_field(name)
    column = connection.ops.quote_name(field.column)
    return column if alias is None else f"{alias}.{column}"


def _active() -> str:
    return apps.get_model("participation", "Session").Status.ACTIVE.value


def counted_statuses() -> list[str]:
    """The session statuses whose answers count (a session that failed its attention checks does not)."""
    status = apps.get_model("participation", "Session").Status
    return [status.ACTIVE.value, status.COMPLETED.value]


# ---- pending: an assignment still to answer (not answered, not withdrawn)


def pending_q(prefix: str = "") -> Q:
    return Q(**{f"{prefix}answered__isnull": True, f"{prefix}withdrawn": False})


def pending_sql(alias: str | None = "a") -> str:
    """The same as SQL on the assignments table under ``alias`` (None: unqualified columns).
    Booleans are compared with NOT, which both PostgreSQL's booleans and SQLite's integers take."""
    answered, withdrawn = _column("Assignment", "answered", alias), _column("Assignment", "withdrawn", alias)
    return f"{answered} IS NULL AND NOT {withdrawn}"


# ---- answered: an assignment answered and kept (not withdrawn)


def answered_q(prefix: str = "") -> Q:
    return Q(**{f"{prefix}answered__isnull": False, f"{prefix}withdrawn": False})


def answered_sql(alias: str | None = "a") -> str:
    answered, withdrawn = _column("Assignment", "answered", alias), _column("Assignment", "withdrawn", alias)
    return f"{answered} IS NOT NULL AND NOT {withdrawn}"


# ---- live: an active session seen after ``since``, whose pending assignments hold their places


def live_session_q(since: dt.datetime, provisional_since: dt.datetime, prefix: str = "") -> Q:
    """Active sessions seen after ``since``; those never shown an item, seen after
    ``provisional_since`` (later than ``since``)."""
    seen = Q(**{f"{prefix}status": _active(), f"{prefix}last_seen__gt": since})
    return seen & (Q(**{f"{prefix}first_served__isnull": False}) | Q(**{f"{prefix}last_seen__gt": provisional_since}))


def live_session_sql(alias: str | None = "s") -> str:
    """SQL with two parameters, ``since`` and ``provisional_since`` (as ``live_session_q``). The
    status is a literal: a prepared statement's generic plan could not otherwise use the partial
    index of live sessions, whose condition it is."""
    status, last_seen = _column("Session", "status", alias), _column("Session", "last_seen", alias)
    first_served = _column("Session", "first_served", alias)
    return f"{status} = '{_active()}' AND {last_seen} > %s AND ({first_served} IS NOT NULL OR {last_seen} > %s)"
