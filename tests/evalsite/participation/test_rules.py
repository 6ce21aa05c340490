"""Each shared rule's two forms, the ORM's Q and the hand-written SQL, select the same rows, on
every combination of the columns they read (run on SQLite and on PostgreSQL)."""

from __future__ import annotations

import datetime as dt
import itertools

import pytest
from django.db import connection

from evalsite.participation import rules
from evalsite.participation.models import Assignment, Session
from tests.evalsite.factories import bare_stimuli, create_study

pytestmark = pytest.mark.django_db

NOW = dt.datetime(2026, 12, 1, 12, tzinfo=dt.UTC)
SINCE = NOW - dt.timedelta(minutes=30)
PROVISIONAL_SINCE = NOW - dt.timedelta(minutes=1)


@pytest.fixture
def assignments():
    """Sessions of every status, seen before and after SINCE and PROVISIONAL_SINCE, shown an item
    or not, each with assignments of every answered/withdrawn combination."""
    bare_stimuli(systems=["full"], sentences=["s1", "s2", "s3", "s4"], emotions=["happy"])
    study = create_study(kind="realism", systems=["full"], sentences=["s1", "s2", "s3", "s4"], emotions=["happy"])
    items = list(study.items.order_by("id"))
    second = dt.timedelta(seconds=1)
    seen = [SINCE - second, SINCE, SINCE + second, PROVISIONAL_SINCE, PROVISIONAL_SINCE + second]
    shown = [None, SINCE]
    for n, (status, last_seen, first_served) in enumerate(itertools.product(Session.Status.values, seen, shown)):
        session = Session.objects.create(
            study=study, participant_id=f"p{n}", seed=n, status=status, started=NOW, last_seen=last_seen,
            first_served=first_served,
        )  # fmt: skip
        for position, (item, (answered, withdrawn)) in enumerate(
            zip(items, itertools.product([None, NOW], [False, True]), strict=True)
        ):
            Assignment.objects.create(
                session=session, item=item, position=position, answered=answered, withdrawn=withdrawn
            )
    return Assignment.objects.all()


def _sql_ids(condition: str, params=()) -> set[int]:
    assignment, session = Assignment._meta.db_table, Session._meta.db_table
    with connection.cursor() as cursor:
        cursor.execute(
            f"SELECT a.id FROM {assignment} a JOIN {session} s ON s.id = a.session_id WHERE {condition}",  # noqa: S608
            list(params),
        )
        return {row[0] for row in cursor.fetchall()}


def _q_ids(q) -> set[int]:
    return set(Assignment.objects.filter(q).values_list("id", flat=True))


def test_pending_is_unanswered_and_kept(assignments):
    expected = set(assignments.filter(answered__isnull=True).exclude(withdrawn=True).values_list("id", flat=True))
    assert expected and _q_ids(rules.pending_q()) == expected == _sql_ids(rules.pending_sql("a"))


def test_answered_is_answered_and_kept(assignments):
    expected = set(assignments.filter(answered__isnull=False).exclude(withdrawn=True).values_list("id", flat=True))
    assert expected and _q_ids(rules.answered_q()) == expected == _sql_ids(rules.answered_sql("a"))


def test_live_sessions_are_active_and_seen_after_the_moment(assignments):
    q_ids = _q_ids(rules.live_session_q(SINCE, PROVISIONAL_SINCE, "session__"))
    adapt = connection.ops.adapt_datetimefield_value
    sql_ids = _sql_ids(rules.live_session_sql("s"), [adapt(SINCE), adapt(PROVISIONAL_SINCE)])
    expected = {
        a.id
        for a in assignments.select_related("session")
        if a.session.status == "active"
        and a.session.last_seen > SINCE
        # A session never shown an item holds its places only for the provisional time.
        and (a.session.first_served is not None or a.session.last_seen > PROVISIONAL_SINCE)
    }
    assert expected and q_ids == expected == sql_ids
    provisional = {a.id for a in assignments.filter(session__first_served__isnull=True)}
    assert provisional & expected and provisional - expected  # both kinds are in the fixture


def test_unqualified_sql_names_the_columns_alone():
    assert (
        rules.pending_sql(None)
        == f"{connection.ops.quote_name('answered')} IS NULL AND NOT {connection.ops.quote_name('withdrawn')}"
    )
