"""The hand-written hot-path reads against the ORM's own answers, on SQLite and on PostgreSQL."""

from __future__ import annotations

import datetime as dt
from collections import Counter

import psycopg
import pytest
from django.db import DatabaseError, IntegrityError, connection, transaction
from django.db.models import Count, Q

from evalsite.participation import rows, services
from evalsite.participation.assignment import live_window
from evalsite.participation.models import Assignment, Response, Session
from evalsite.studies.models import Item, Study
from tests.evalsite.factories import create_study, preference_study_with_checks
from tests.evalsite.helpers import second_connection

pytestmark = pytest.mark.django_db
T0 = dt.datetime(2026, 12, 1, 9, 0, 0, 250_000, tzinfo=dt.UTC)


@pytest.fixture
def study(clip_library, media_root):
    return preference_study_with_checks(clip_library, ratings_per_item=3)


def _fields(instance) -> dict:
    return {field.attname: getattr(instance, field.attname) for field in type(instance)._meta.concrete_fields}


def _started(study, n: int) -> list[Session]:
    return [
        services.session_start(study=study, participant_id=f"p{i}", consent=True, now=T0, seed=i).session
        for i in range(n)
    ]


def test_session_by_token_builds_the_instances_the_orm_does(study):
    (session,) = _started(study, 1)
    found = rows.session_by_token(session.token)
    reference = Session.objects.select_related("study").get(pk=session.pk)
    assert _fields(found) == _fields(reference)
    assert _fields(found.study) == _fields(reference.study)
    assert isinstance(found.platform, dict) and found.started == T0  # JSON and aware datetimes converted
    assert rows.session_by_token("no-such-token") is None


def test_assignments_match_select_related_in_order_with_items_and_stimuli(study):
    (session,) = _started(study, 1)
    reference = list(
        Assignment.objects.select_related("item", "item__first", "item__second")
        .filter(session=session, answered__isnull=True, withdrawn=False)
        .order_by("position")
    )
    found = rows.assignments(session)
    assert [a.pk for a in found] == [a.pk for a in reference] and len(found) == 6  # practice, 4, trap
    for mine, theirs in zip(found, reference, strict=True):
        assert _fields(mine) == _fields(theirs)
        assert _fields(mine.item) == _fields(theirs.item)
        assert _fields(mine.item.first) == _fields(theirs.item.first)
        assert (mine.item.second and _fields(mine.item.second)) == (theirs.item.second and _fields(theirs.item.second))
        assert mine.session is session
    trap = next(a for a in found if a.item.role == Item.Role.TRAP)
    assert trap.item.expected == ["first"]  # JSON decoded
    assert [a.pk for a in rows.assignments(session, limit=2)] == [a.pk for a in reference[:2]]


def test_single_stimulus_items_come_back_without_a_second(study):
    emotion = create_study(
        kind="emotion", systems=["full"], sentences=["s1"], emotions=["happy", "sad"],
        traps=[{"first": {"system": "cards", "role": "trap"}}],
    )  # fmt: skip
    session = services.session_start(study=emotion, participant_id="e", consent=True, now=T0, seed=1).session
    found = rows.assignments(session)
    assert len(found) == 3 and all(a.item.second is None for a in found)  # the LEFT JOIN's misses
    assert {tuple(a.item.expected) for a in found} == {(), ("angry",)}


def test_assignments_add_the_named_item_whatever_its_state(study):
    (session,) = _started(study, 1)
    first, second, *_ = rows.assignments(session)
    Assignment.objects.filter(pk=first.pk).update(answered=T0)
    Assignment.objects.filter(pk=second.pk).update(withdrawn=True)
    pending = [a.pk for a in rows.assignments(session)]
    assert first.pk not in pending and second.pk not in pending
    with_answered = rows.assignments(session, item_id=first.item_id, for_update=True)
    assert [a.pk for a in with_answered] == [first.pk, *pending]
    assert with_answered[0].answered == T0
    assert [a.pk for a in rows.assignments(session, item_id=second.item_id)] == [second.pk, *pending]
    # The named item first even when others come before it: then limit=2 still holds the one shown.
    last = pending[-1]
    named = rows.assignments(session, item_id=Assignment.objects.get(pk=last).item_id, limit=2)
    assert [a.pk for a in named] == [last, pending[0]]


def test_progress_matches_the_orm_aggregate(study):
    sessions = _started(study, 2)
    pending = rows.assignments(sessions[0])
    Assignment.objects.filter(pk__in=[pending[0].pk, pending[1].pk]).update(answered=T0)  # practice + one
    Assignment.objects.filter(pk=pending[2].pk).update(withdrawn=True)
    for session in sessions:
        expected = (
            Assignment.objects.filter(session=session, withdrawn=False)
            .exclude(item__role=Item.Role.PRACTICE)
            .aggregate(done=Count("pk", filter=Q(answered__isnull=False)), total=Count("pk"))
        )
        assert rows.progress(session) == expected
    assert rows.progress(sessions[0]) == {"done": 1, "total": 4}


def test_item_fill_rows_count_what_the_orm_counts(study):
    sessions = _started(study, 3)
    Session.objects.filter(pk=sessions[2].pk).update(last_seen=T0 - dt.timedelta(hours=2))  # lapsed
    answered = rows.assignments(sessions[0])[1]
    Assignment.objects.filter(pk=answered.pk).update(answered=T0)
    window = live_window(study, T0)
    since = window.since
    live, items = rows.item_fill_rows(study, window)
    reference = Counter()
    swapped = Counter()
    for a in Assignment.objects.filter(
        session__study=study, session__status="active", session__last_seen__gt=since,
        answered__isnull=True, withdrawn=False,
    ):  # fmt: skip
        reference[a.item_id] += 1
        swapped[a.item_id] += a.swapped
    assert {item: (n, s) for item, n, s in live} == {item: (n, swapped[item]) for item, n in reference.items()}
    test = set(Item.objects.filter(study=study, role=Item.Role.TEST).values_list("id", flat=True))
    assert sum(n for item, n, _ in live if item in test) == 4 + 3  # two live sessions' test items, one answered
    assert sum(n for item, n, _ in live if item not in test) == 2 * 2  # and their practice item and trap
    test_items = Item.objects.filter(study=study, role=Item.Role.TEST).order_by("id")
    assert [tuple(row) for row in items] == list(
        test_items.values_list("id", "target_ratings", "complete_ratings", "complete_swapped")
    )
    live_without, _ = rows.item_fill_rows(study, window, exclude_session=sessions[1])
    assert sum(n for item, n, _ in live_without if item in test) == 3


def test_a_failing_query_raises_djangos_database_error():
    # The API turns django.db's errors into 503s; psycopg's own would escape as 500s.
    with pytest.raises(DatabaseError):
        rows._fetch(connection, "SELECT no_such_column FROM participation_session", [])


@pytest.mark.skipif(connection.vendor != "postgresql", reason="prepared statements are PostgreSQL's")
def test_hot_reads_are_prepared_statements_on_postgresql(study):
    (session,) = _started(study, 1)

    def prepared() -> list[str]:
        with connection.cursor() as cursor:
            cursor.execute("SELECT statement FROM pg_prepared_statements")
            return [statement for (statement,) in cursor.fetchall()]

    threshold = connection.connection.prepare_threshold
    assert threshold == 5  # DATABASE_URL's default
    for _ in range(threshold - 1):
        rows.session_by_token(session.token)
    assert not any("WHERE s.token = $1" in statement for statement in prepared())  # not yet worth it
    for _ in range(threshold + 1):
        rows.session_by_token(session.token)
        rows.assignments(session, limit=2)
        rows.progress(session)
    prepared = prepared()
    assert any("WHERE s.token = $1" in statement for statement in prepared)
    assert any("ORDER BY a.position LIMIT $2" in statement for statement in prepared)
    assert any(statement.startswith("SELECT COUNT(a.answered)") for statement in prepared)


def test_save_fields_writes_only_the_named_fields(study):
    (session,) = _started(study, 1)
    later = T0 + dt.timedelta(minutes=3, microseconds=17)
    session.last_seen, session.user_agent = later, "not written"
    rows.save_fields(session, "last_seen")
    stored = Session.objects.get(pk=session.pk)
    assert stored.last_seen == later and stored.user_agent != "not written"
    assert not Session.objects.filter(last_seen__gt=later).exists()  # stored in the ORM's own format


def test_insert_stores_what_the_orm_reads_back_and_sets_the_key(study):
    (session,) = _started(study, 1)
    assignment = rows.assignments(session)[1]
    response = Response.answering(
        assignment, answer="left", canonical="first", correct=None, response_ms=1234,
        played={"left": 2.0, "right": 1.5}, created=T0,
    )  # fmt: skip
    rows.insert(response)
    assert response.pk is not None and not response._state.adding
    stored = Response.objects.get(pk=response.pk)
    assert _fields(stored) == _fields(response)
    assert stored.played == {"left": 2.0, "right": 1.5}  # JSON through the field's own encoding
    with pytest.raises(IntegrityError), transaction.atomic():  # one response per assignment, as with the ORM
        rows.insert(Response.answering(assignment, answer="x", canonical="x", response_ms=1, played={}, created=T0))


def test_count_rating_adds_one_and_one_swapped_when_swapped(study):
    item = Item.objects.filter(study=study, role=Item.Role.TEST).first()
    rows.count_rating(item.pk, swapped=True)
    rows.count_rating(item.pk, swapped=False)
    item.refresh_from_db()
    assert (item.complete_ratings, item.complete_swapped) == (2, 1)


def test_insert_many_stores_every_row_in_one_statement(study):
    (session,) = _started(study, 1)
    items = list(Item.objects.filter(study=study, role=Item.Role.TEST).exclude(assignments__session=session)[:3])
    new = [
        Assignment(session=session, item_id=item.pk, position=100 + i, swapped=bool(i % 2), served=T0 if i else None)
        for i, item in enumerate(items)
    ]
    rows.insert_many(new)
    rows.insert_many([])  # nothing to store is not an error
    stored = Assignment.objects.filter(session=session, position__gte=100).order_by("position")
    assert [(a.item_id, a.position, a.swapped, a.served, a.answered, a.withdrawn) for a in stored] == [
        (a.item_id, a.position, a.swapped, a.served, None, False) for a in new
    ]


def test_lock_study_reads_the_row_again(study):
    Study.objects.filter(pk=study.pk).update(is_open=False)  # changed since ``study`` was read
    with transaction.atomic():
        locked = rows.lock_study(study)
    assert _fields(locked) == _fields(Study.objects.get(pk=study.pk)) and locked.is_open is False


def test_fixed_items_are_the_practice_and_the_attention_checks_in_id_order(study):
    expected = Item.objects.filter(study=study).exclude(role=Item.Role.TEST).order_by("id")
    found = rows.fixed_items(study)
    assert [_fields(item) for item in found] == [_fields(item) for item in expected]
    assert sorted(item.role for item in found) == [Item.Role.PRACTICE, Item.Role.TRAP]


def test_session_of_finds_the_participants_session_only(study):
    sessions = _started(study, 2)
    found = rows.session_of(study, "p1")
    assert _fields(found) == _fields(Session.objects.get(pk=sessions[1].pk)) and found.study is study
    assert rows.session_of(study, "nobody") is None


@pytest.mark.skipif(connection.vendor != "postgresql", reason="row locks are PostgreSQL's")
@pytest.mark.django_db(transaction=True)  # committed rows: another connection must see them
def test_lock_study_holds_an_exclusive_row_lock_on_postgresql(study):
    with second_connection() as other:
        share = "SELECT 1 FROM studies_study WHERE id = %s FOR SHARE NOWAIT"
        other.execute(share, [study.pk])  # nobody holds it yet
        with transaction.atomic():
            rows.lock_study(study)
            with pytest.raises(psycopg.errors.LockNotAvailable):
                other.execute(share, [study.pk])
        other.execute(share, [study.pk])  # released with the transaction


def test_lock_session_and_study_by_slug_read_what_the_orm_reads(study):
    (session,) = _started(study, 1)
    with transaction.atomic():
        locked = rows.lock_session(session)
    reference = Session.objects.select_related("study").get(pk=session.pk)
    assert _fields(locked) == _fields(reference) and _fields(locked.study) == _fields(reference.study)
    assert _fields(rows.study_by_slug(study.slug)) == _fields(Study.objects.get(slug=study.slug))
    assert rows.study_by_slug("no-such-study") is None


def test_completion_counts_match_the_orm_counts(study):
    session, other = _started(study, 2)
    pending = rows.assignments(session)
    Assignment.objects.filter(pk=pending[0].pk).update(answered=T0)
    Assignment.objects.filter(pk=pending[1].pk).update(withdrawn=True)
    for assignment, correct in ((pending[0], False), (rows.assignments(other)[0], False)):
        Response.answering(
            assignment, answer="x", canonical="x", correct=correct, response_ms=1, played={}, created=T0
        ).save()
    remaining = Assignment.objects.filter(session=session, answered__isnull=True, withdrawn=False).count()
    failures = Response.objects.filter(assignment__session=session, correct=False).count()
    assert rows.completion_counts(session) == (remaining, failures) == (len(pending) - 2, 1)
    Response.objects.filter(assignment=pending[0]).update(correct=None)  # not an attention check
    assert rows.completion_counts(session) == (len(pending) - 2, 0)


def _response(assignment, answer="left") -> Response:
    return Response.answering(
        assignment, answer=answer, canonical="first", correct=None, response_ms=900,
        played={"left": 2.0}, created=T0,
    )  # fmt: skip


def test_record_answer_stores_everything_once_and_returns_the_progress(study):
    (session,) = _started(study, 1)
    practice, rated, following, *_ = rows.assignments(session)
    assert practice.item.role == Item.Role.PRACTICE and rated.item.role == Item.Role.TEST
    later = T0 + dt.timedelta(seconds=7, microseconds=3)
    before = Item.objects.get(pk=rated.item_id)
    response = _response(rated)
    progress = rows.record_answer(response, count=True, serve=following, session=session, now=later)
    assert progress == rows.progress(session)  # the statement's own writes counted
    assert progress["done"] == 1
    stored = Response.objects.get(assignment=rated)
    assert response.pk == stored.pk and _fields(stored) == _fields(response)
    assert Assignment.objects.get(pk=rated.pk).answered == later == rated.answered
    assert Assignment.objects.get(pk=following.pk).served == later == following.served
    after = Item.objects.get(pk=rated.item_id)
    assert after.complete_ratings == before.complete_ratings + 1
    assert after.complete_swapped == before.complete_swapped + rated.swapped
    # A second answer to it writes nothing: no response, no count, no new serving time.
    assert rows.record_answer(_response(rated, "right"), count=True, serve=following, session=session, now=T0) is None
    assert Response.objects.filter(assignment=rated).count() == 1
    assert Item.objects.get(pk=rated.item_id).complete_ratings == after.complete_ratings
    assert Assignment.objects.get(pk=following.pk).served == later


def test_record_answer_leaves_a_withdrawn_assignment_and_counts_only_when_told(study):
    (session,) = _started(study, 1)
    practice, rated, following, *_ = rows.assignments(session)
    Assignment.objects.filter(pk=following.pk).update(withdrawn=True)
    assert rows.record_answer(_response(following), count=True, serve=None, session=session, now=T0) is None
    assert not Response.objects.filter(assignment=following).exists()
    counts = Item.objects.get(pk=practice.item_id).complete_ratings
    progress = rows.record_answer(_response(practice), count=False, serve=None, session=session, now=T0)
    assert progress == rows.progress(session) and progress["done"] == 0  # the practice item is not counted
    assert Item.objects.get(pk=practice.item_id).complete_ratings == counts
    assert Assignment.objects.get(pk=rated.pk).served is None  # served nothing it was not told to


def _at_once(call, copies: int) -> list:
    """``call()`` from ``copies`` threads released together, each on its own connection."""
    from concurrent.futures import ThreadPoolExecutor
    from threading import Barrier

    from django.db import connections

    barrier = Barrier(copies)

    def run(_):
        try:
            barrier.wait()
            return call()
        finally:
            connections.close_all()

    with ThreadPoolExecutor(copies) as pool:
        return list(pool.map(run, range(copies)))


@pytest.mark.skipif(connection.vendor != "postgresql", reason="concurrent writers need PostgreSQL's row locks")
@pytest.mark.django_db(transaction=True)
def test_copies_of_one_session_start_at_once_make_one_session(study):
    """Of copies of one start sent together (a double click, a repeated request) one starts the
    session and the others, queued behind it for the study's lock, resume it."""
    for participant in ("p1", "p2", "p3"):
        starts = _at_once(
            lambda participant=participant: services.session_start(
                study=study, participant_id=participant, consent=True, now=T0, browser_key=f"key-{participant}"
            ),
            copies=4,
        )
        assert sorted(start.resumed for start in starts) == [False, True, True, True]
        assert len({start.session.pk for start in starts}) == 1
        session = Session.objects.get(study=study, participant_id=participant)
        assert session.assignments.count() == len(rows.assignments(starts[0].session))


@pytest.mark.skipif(connection.vendor != "postgresql", reason="concurrent writers need PostgreSQL's row locks")
@pytest.mark.django_db(transaction=True)
def test_copies_of_one_answer_sent_at_once_are_stored_once(study):
    """The answer is written without a lock taken first: of simultaneous copies, one is stored
    and every other is told it was answered already, on every try."""
    from evalsite.core.errors import Conflict

    copies, tries = 4, 4  # (the study has places for four sessions)
    outcomes = []
    for session in _started(study, tries):
        shown = services.current_assignment(session, now=T0)

        def answer(session=session, shown=shown):
            try:
                services.response_record(
                    session=session, item=shown.item_id, answer="left", response_ms=900,
                    played={"left": 9.0, "right": 9.0}, now=T0 + dt.timedelta(seconds=30),
                )  # fmt: skip
                return "stored"
            except Conflict as conflict:
                return conflict.code

        outcomes.append(Counter(_at_once(answer, copies)))
        assert Response.objects.filter(assignment__session=session, assignment__item_id=shown.item_id).count() == 1
    assert all(outcome == Counter(stored=1, already_answered=copies - 1) for outcome in outcomes), outcomes
    # The practice item is every session's first: its counter is never touched.
    practice = Item.objects.get(study=study, role=Item.Role.PRACTICE)
    assert practice.complete_ratings == 0
