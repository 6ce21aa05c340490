"""Hand-written SQL for the participant API's hot paths: ``next`` and ``responses``, which every
answer makes, and session starts (which hold the study's lock) and completions, one per session.

On the benchmark machine the ORM spends 0.4-1.2 ms of CPU building each of these statements, two
to ten times what the database spends on them; at the crowd load of issue 9 that was most of the
site's CPU (docs/reliability.md). The SQL here is built once per process and database from the
models' own metadata: table and column names, the fields' own conversions of what goes in, and
the back end's converters for what comes back. So it follows the schema as migrations change it;
reads return ordinary model instances with their related objects attached, as ``select_related``
would, and writes take them. Writes send no model signals (none of these models has receivers).

Every rule stays in ``services``; this module only moves rows.
"""

from __future__ import annotations

import functools

import psycopg
from django.db import DEFAULT_DB_ALIAS, connection, connections, transaction
from django.db.models import Model

from evalsite.participation import rules
from evalsite.participation.models import Assignment, Response, Session
from evalsite.studies.models import Item, Stimulus, Study


class _Columns:
    """One model's columns under a table alias, and how to turn them back into an instance."""

    def __init__(self, model: type[Model], alias: str):
        quote = connection.ops.quote_name
        self.model, self.alias = model, alias
        fields = model._meta.concrete_fields
        self.attnames = [field.attname for field in fields]
        self.sql = ", ".join(f"{quote(alias)}.{quote(field.column)}" for field in fields)
        self.width = len(fields)
        # The converters the ORM's compiler would apply (SQLite's datetimes and booleans, JSON).
        self.converters = []
        for i, field in enumerate(fields):
            column = field.get_col(alias)
            converters = connection.ops.get_db_converters(column) + field.get_db_converters(connection)
            if converters:
                self.converters.append((i, converters, column))

    def build(self, db, row: tuple, start: int) -> Model | None:
        """The instance from ``row[start:start + width]``; None for a LEFT JOIN that found nothing."""
        values = list(row[start : start + self.width])
        if values[0] is None:
            return None
        for i, converters, expression in self.converters:
            for converter in converters:
                values[i] = converter(values[i], expression, db)
        return self.model.from_db(db.alias, self.attnames, values)


def _table(model: type[Model]) -> str:
    return connection.ops.quote_name(model._meta.db_table)


def _inserted_fields(model: type[Model]) -> list:
    """The fields an INSERT gives values for: all but the generated primary key."""
    return [field for field in model._meta.concrete_fields if not field.primary_key]


def _db():
    """The default connection itself: each use of Django's ``connection`` proxy is a look-up in
    a context-local store, and building rows used it thousands of times a second."""
    return connections[DEFAULT_DB_ALIAS]


def _fetch(db, sql: str, params: list, rows: bool = True) -> list[tuple]:
    """Run one of this module's statements on ``db``; its rows if ``rows``, else [].

    On PostgreSQL it becomes a prepared statement of the connection once the connection has run
    it ``prepare_threshold`` times (5 unless ``DATABASE_URL`` says otherwise): planning these
    joins took 1-1.7 ms of the server's CPU each time, more than running them, and Django's own
    cursor binds on the client side, so it never prepares. A short-lived connection never pays
    for preparing what it would not reuse."""
    if db.vendor != "postgresql":
        with db.cursor() as cursor:
            cursor.execute(sql, params)
            return cursor.fetchall() if rows else []
    db.ensure_connection()
    db.validate_no_broken_transaction()
    # Django's wrapper turns psycopg's errors into django.db's (an unreachable database is then
    # a 503 like any other query's) and marks the connection for replacement.
    with db.wrap_database_errors, psycopg.Cursor(db.connection) as cursor:
        cursor.execute(sql, params)
        return cursor.fetchall() if rows else []


# The columns the session and study look-ups go by; the keys are this module's, never a caller's.
_SESSION_KEYS = {"token": "s.token", "id": "s.id"}
_STUDY_KEYS = {"id": "st.id", "slug": "st.slug"}


@functools.cache
def _session_query(vendor: str, key: str, for_update: bool) -> tuple[str, _Columns, _Columns]:
    session, study = _Columns(Session, "s"), _Columns(Study, "st")
    sql = (
        f"SELECT {session.sql}, {study.sql} FROM {_table(Session)} s "
        f"INNER JOIN {_table(Study)} st ON st.id = s.study_id WHERE {_SESSION_KEYS[key]} = %s"
    )
    if for_update:  # the session's row only: the study's is every session start's to lock
        sql += " FOR UPDATE OF s"
    return sql, session, study


def _session_with_study(key: str, value, for_update: bool = False) -> Session | None:
    db = _db()
    sql, session_columns, study_columns = _session_query(
        db.vendor, key, for_update and db.features.has_select_for_update
    )
    found = _fetch(db, sql, [value])
    if not found:
        return None
    row = found[0]
    session = session_columns.build(db, row, 0)
    session.study = study_columns.build(db, row, session_columns.width)
    return session


def session_by_token(token: str) -> Session | None:
    """The session with this token, its study attached; None if there is none."""
    return _session_with_study("token", token)


def lock_session(session: Session) -> Session:
    """The session's row, read again with its study and locked until the transaction ends (on
    PostgreSQL; SQLite's write transactions are serialised already)."""
    return _session_with_study("id", session.pk, for_update=True)


@functools.cache
def _study_query(vendor: str, key: str, for_update: bool) -> tuple[str, _Columns]:
    study = _Columns(Study, "st")
    sql = f"SELECT {study.sql} FROM {_table(Study)} st WHERE {_STUDY_KEYS[key]} = %s"
    return sql + (" FOR UPDATE" if for_update else ""), study


def _study(key: str, value, for_update: bool = False) -> Study | None:
    db = _db()
    sql, columns = _study_query(db.vendor, key, for_update and db.features.has_select_for_update)
    found = _fetch(db, sql, [value])
    return columns.build(db, found[0], 0) if found else None


def study_by_slug(slug: str) -> Study | None:
    """The study with this slug, or None."""
    return _study("slug", slug)


def lock_study(study: Study) -> Study:
    """The study's row, read again and locked until the transaction ends (on PostgreSQL; SQLite's
    write transactions are serialised already)."""
    return _study("id", study.pk, for_update=True)


@functools.cache
def _completion_query(vendor: str) -> str:
    return (
        f"SELECT (SELECT COUNT(*) FROM {_table(Assignment)} a WHERE a.session_id = %s AND {rules.pending_sql('a')}), "
        f"(SELECT COUNT(*) FROM {_table(Response)} r INNER JOIN {_table(Assignment)} a "
        "ON a.id = r.assignment_id WHERE a.session_id = %s AND NOT r.correct)"
    )


def completion_counts(session: Session) -> tuple[int, int]:
    """The session's items still to answer, and its failed attention checks."""
    db = _db()
    ((remaining, failures),) = _fetch(db, _completion_query(db.vendor), [session.pk, session.pk])
    return remaining, failures


@functools.cache
def _fixed_items_query(vendor: str) -> tuple[str, _Columns]:
    item = _Columns(Item, "i")
    sql = f"SELECT {item.sql} FROM {_table(Item)} i WHERE i.study_id = %s AND i.role <> %s ORDER BY i.id"
    return sql, item


def fixed_items(study: Study) -> list[Item]:
    """The study's items that every participant gets (practice, gold, trap), in id order."""
    db = _db()
    sql, columns = _fixed_items_query(db.vendor)
    return [columns.build(db, row, 0) for row in _fetch(db, sql, [study.pk, Item.Role.TEST.value])]


@functools.cache
def _session_of_query(vendor: str) -> tuple[str, _Columns]:
    session = _Columns(Session, "s")
    return f"SELECT {session.sql} FROM {_table(Session)} s WHERE s.study_id = %s AND s.participant_id = %s", session


def session_of(study: Study, participant_id: str) -> Session | None:
    """The participant's session of this study, if they have one (there is at most one)."""
    db = _db()
    sql, columns = _session_of_query(db.vendor)
    found = _fetch(db, sql, [study.pk, participant_id])
    if not found:
        return None
    session = columns.build(db, found[0], 0)
    session.study = study
    return session


@functools.cache
def _assignments_query(vendor: str, with_item: bool, limit: bool, for_update: bool) -> tuple[str, list[_Columns]]:
    columns = [_Columns(Assignment, "a"), _Columns(Item, "i"), _Columns(Stimulus, "f"), _Columns(Stimulus, "g")]
    where = f"({rules.pending_sql('a')}) OR a.item_id = %s" if with_item else rules.pending_sql("a")
    order = "CASE WHEN a.item_id = %s THEN 0 ELSE 1 END, a.position" if with_item else "a.position"
    sql = (
        f"SELECT {', '.join(c.sql for c in columns)} FROM {_table(Assignment)} a "
        f"INNER JOIN {_table(Item)} i ON i.id = a.item_id "
        f"INNER JOIN {_table(Stimulus)} f ON f.id = i.first_id "
        f"LEFT OUTER JOIN {_table(Stimulus)} g ON g.id = i.second_id "
        f"WHERE a.session_id = %s AND ({where}) ORDER BY {order}"
    )
    if limit:
        sql += " LIMIT %s"
    if for_update:  # the assignment rows only: the items' rows are every session's to count on
        sql += " FOR UPDATE OF a"
    return sql, columns


def assignments(
    session: Session, *, item_id: int | None = None, limit: int | None = None, for_update: bool = False
) -> list[Assignment]:
    """The session's unanswered, not withdrawn assignments in their order, each with its item
    and the item's stimuli attached; the first ``limit`` of them if given.

    With ``item_id``, that item's assignment comes first, whatever its state, then the pending
    ones: ``limit=2`` is enough to tell whether it is the item being shown.

    ``for_update`` locks the assignment rows until the transaction ends (on PostgreSQL; SQLite's
    write transactions are serialised already).
    """
    db = _db()
    for_update = for_update and db.features.has_select_for_update
    sql, (assignment_columns, item_columns, first_columns, second_columns) = _assignments_query(
        db.vendor, item_id is not None, limit is not None, for_update
    )
    named = [] if item_id is None else [item_id]
    params = [session.pk, *named, *named, *([] if limit is None else [limit])]
    found = []
    for row in _fetch(db, sql, params):
        assignment = assignment_columns.build(db, row, 0)
        item = item_columns.build(db, row, assignment_columns.width)
        start = assignment_columns.width + item_columns.width
        item.first = first_columns.build(db, row, start)
        item.second = second_columns.build(db, row, start + first_columns.width)
        assignment.item = item
        assignment.session = session
        found.append(assignment)
    return found


@functools.cache
def _progress_query(vendor: str) -> str:
    # NOT EXISTS rather than a join: a session has a dozen assignments, and the planner would
    # otherwise hash-join them against every item of the study.
    return (
        "SELECT COUNT(a.answered), COUNT(*) "
        f"FROM {_table(Assignment)} a WHERE a.session_id = %s AND NOT a.withdrawn AND NOT EXISTS "
        f"(SELECT 1 FROM {_table(Item)} i WHERE i.id = a.item_id AND i.role = %s)"
    )


def progress(session: Session) -> dict:
    """``{"done", "total"}``: the session's rated items answered and in all (practice not counted)."""
    db = _db()
    ((done, total),) = _fetch(db, _progress_query(db.vendor), [session.pk, Item.Role.PRACTICE.value])
    return {"done": done, "total": total}


def _column(model: type[Model], name: str) -> str:
    return connection.ops.quote_name(model._meta.get_field(name).column)


@functools.cache
def _record_statement(vendor: str) -> tuple[str, list]:
    """One statement for all of an answer's writes (PostgreSQL; see :func:`record_answer`)."""
    quote = connection.ops.quote_name
    fields = _inserted_fields(Response)
    columns = ", ".join(quote(field.column) for field in fields)
    # Typed: in INSERT ... SELECT a NULL or a string parameter would otherwise be taken as text.
    values = ", ".join(f"%s::{field.db_type(connection)}" for field in fields)
    assignment, item = _table(Assignment), _table(Item)
    answered, served, pk = _column(Assignment, "answered"), _column(Assignment, "served"), quote("id")
    complete, swapped = _column(Item, "complete_ratings"), _column(Item, "complete_swapped")
    sql = (
        f"WITH answered AS (UPDATE {assignment} SET {answered} = %s WHERE {pk} = %s "
        f"AND {rules.pending_sql(None)} RETURNING {pk}), "
        f"stored AS (INSERT INTO {_table(Response)} ({columns}) SELECT {values} FROM answered RETURNING {pk}), "
        f"counted AS (UPDATE {item} SET {complete} = {complete} + 1, {swapped} = {swapped} + %s "
        f"FROM answered WHERE {item}.{pk} = %s AND %s), "
        f"shown AS (UPDATE {assignment} SET {served} = %s FROM answered "
        f"WHERE {assignment}.{pk} = %s::bigint AND {assignment}.{served} IS NULL) "
        f"SELECT stored.{pk}, p.* FROM stored, ({_progress_query(vendor)}) p"
    )
    return sql, fields


@functools.cache
def _answer_statements(vendor: str) -> tuple[str, str]:
    """The guarded writes of :func:`record_answer`, one by one (SQLite)."""
    assignment, answered, served = _table(Assignment), _column(Assignment, "answered"), _column(Assignment, "served")
    pk = connection.ops.quote_name("id")
    answer = f"UPDATE {assignment} SET {answered} = %s WHERE {pk} = %s AND {rules.pending_sql(None)} RETURNING {pk}"
    serve = f"UPDATE {assignment} SET {served} = %s WHERE {pk} = %s AND {served} IS NULL"
    return answer, serve


def record_answer(response: Response, *, count: bool, serve: Assignment | None, session: Session, now) -> dict | None:
    """Store a response to its assignment, if that is still unanswered and not withdrawn: the
    response, the assignment's ``answered`` time (``now``), one more complete rating of its item
    if ``count``, and ``serve``'s ``served`` time if it has none; all or nothing. Returns the
    session's progress (:func:`progress`) with the answer counted, or None, having written
    nothing, when the assignment was answered or withdrawn meanwhile.

    On PostgreSQL this is one statement, so it needs no transaction around it: each round trip
    to the server cost about 0.15 ms of its CPU and as much of the site's. On SQLite the writes go
    one by one in a transaction.
    """
    db = _db()
    found = response.assignment
    at = Assignment._meta.get_field("answered").get_db_prep_save(now, db)
    serve_id = None if serve is None else serve.pk
    practice = Item.Role.PRACTICE.value
    if db.vendor == "postgresql":
        sql, fields = _record_statement(db.vendor)
        values = [field.get_db_prep_save(field.pre_save(response, add=True), db) for field in fields]
        params = [at, found.pk, *values, int(found.swapped), found.item_id, count, at, serve_id, session.pk, practice]
        stored = _fetch(db, sql, params)
        if not stored:
            return None
        ((response.pk, done, total),) = stored
        # The statement's own snapshot is from before its writes.
        done += found.item.role != practice
    else:
        answer_sql, serve_sql = _answer_statements(db.vendor)
        with transaction.atomic(using=db.alias):
            if not _fetch(db, answer_sql, [at, found.pk]):
                return None
            insert(response)
            if count:
                count_rating(found.item_id, found.swapped)
            if serve_id is not None:
                _fetch(db, serve_sql, [at, serve_id], rows=False)
            ((done, total),) = _fetch(db, _progress_query(db.vendor), [session.pk, practice])
    response._state.adding, response._state.db = False, db.alias
    found.answered = now
    if serve is not None:
        serve.served = now
    return {"done": done, "total": total}


@functools.cache
def _fill_queries(vendor: str, excluding: bool) -> tuple[str, str]:
    # Reservations of every item, fixed ones too: the caller keeps the test items' (joining the
    # items here to pick them cost a hash join over all of the study's items).
    reserved = (
        "SELECT a.item_id, COUNT(*), SUM(CASE WHEN a.swapped THEN 1 ELSE 0 END) "
        f"FROM {_table(Assignment)} a INNER JOIN {_table(Session)} s ON s.id = a.session_id "
        f"WHERE s.study_id = %s AND {rules.live_session_sql('s')} "
        f"AND {rules.pending_sql('a')}{' AND a.session_id <> %s' if excluding else ''} GROUP BY a.item_id"
    )
    items = (
        f"SELECT id, target_ratings, complete_ratings, complete_swapped FROM {_table(Item)} "
        "WHERE study_id = %s AND role = %s ORDER BY id"
    )
    return reserved, items


def item_fill_rows(study: Study, window, exclude_session: Session | None = None) -> tuple[list, list]:
    """What :func:`evalsite.participation.assignment.item_fills` counts, as rows.

    Returns the live reservations per item, ``(item_id, reserved, reserved_swapped)`` for the
    unanswered, not withdrawn assignments of live sessions (``window``, an ``assignment.LiveWindow``)
    (``exclude_session``'s left out; the fixed items' are there too, for the caller to drop);
    then every test item as ``(id, target, complete, complete_swapped)`` in id order. Read in
    that order: see ``item_fills``.
    """
    db = _db()
    reserved_sql, items_sql = _fill_queries(db.vendor, exclude_session is not None)
    test = Item.Role.TEST.value
    since = db.ops.adapt_datetimefield_value(window.since)
    provisional_since = db.ops.adapt_datetimefield_value(window.provisional_since)
    excluded = [] if exclude_session is None else [exclude_session.pk]
    reserved = _fetch(db, reserved_sql, [study.pk, since, provisional_since, *excluded])
    return reserved, _fetch(db, items_sql, [study.pk, test])


@functools.cache
def _update_statement(vendor: str, model: type[Model], names: tuple[str, ...]) -> tuple[str, list]:
    quote = connection.ops.quote_name
    fields = [model._meta.get_field(name) for name in names]
    assignments = ", ".join(f"{quote(field.column)} = %s" for field in fields)
    return f"UPDATE {_table(model)} SET {assignments} WHERE {quote(model._meta.pk.column)} = %s", fields


def save_fields(instance: Model, *names: str) -> None:
    """Write these fields of a stored ``instance``: ``instance.save(update_fields=names)``."""
    db = _db()
    sql, fields = _update_statement(db.vendor, type(instance), names)
    values = [field.get_db_prep_save(getattr(instance, field.attname), db) for field in fields]
    _fetch(db, sql, [*values, instance.pk], rows=False)


@functools.cache
def _insert_statement(vendor: str, model: type[Model]) -> tuple[str, list]:
    quote = connection.ops.quote_name
    fields = _inserted_fields(model)
    columns = ", ".join(quote(field.column) for field in fields)
    marks = ", ".join(["%s"] * len(fields))
    pk = quote(model._meta.pk.column)
    return f"INSERT INTO {_table(model)} ({columns}) VALUES ({marks}) RETURNING {pk}", fields


def insert(instance: Model) -> None:
    """Store a new ``instance`` and give it its primary key: ``instance.save()`` for a new row."""
    db = _db()
    sql, fields = _insert_statement(db.vendor, type(instance))
    values = [field.get_db_prep_save(field.pre_save(instance, add=True), db) for field in fields]
    ((instance.pk,),) = _fetch(db, sql, values)
    instance._state.adding, instance._state.db = False, db.alias


@functools.cache
def _insert_many_statement(vendor: str, model: type[Model], count: int) -> tuple[str, list]:
    quote = connection.ops.quote_name
    fields = _inserted_fields(model)
    columns = ", ".join(quote(field.column) for field in fields)
    row = "(" + ", ".join(["%s"] * len(fields)) + ")"
    return f"INSERT INTO {_table(model)} ({columns}) VALUES {', '.join([row] * count)}", fields


def insert_many(instances: list[Model]) -> None:
    """Store new instances of one model in one statement; their primary keys are not read back
    (``bulk_create`` without them)."""
    if not instances:
        return
    db = _db()
    sql, fields = _insert_many_statement(db.vendor, type(instances[0]), len(instances))
    values = [
        field.get_db_prep_save(field.pre_save(instance, add=True), db) for instance in instances for field in fields
    ]
    _fetch(db, sql, values, rows=False)


@functools.cache
def _count_statement(vendor: str) -> str:
    return (
        f"UPDATE {_table(Item)} SET complete_ratings = complete_ratings + 1, "
        "complete_swapped = complete_swapped + %s WHERE id = %s"
    )


def count_rating(item_id: int, swapped: bool) -> None:
    """One more complete rating of the item (and of its swapped order, if ``swapped``)."""
    db = _db()
    _fetch(db, _count_statement(db.vendor), [int(swapped), item_id], rows=False)
