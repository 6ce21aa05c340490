"""A study's responses as arrays: one query for the responses, one for the items.

Analysis runs on these arrays (numpy counting), so a million responses take seconds, and the
statistics can be tested on arrays built by hand without a database.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from django.db import connection
from django.db.models import Max, Min

from evalsite.participation import rules
from evalsite.participation.models import Response, Session
from evalsite.studies.models import Item, Study
from evalsite.tasks import kind_of


@dataclass(frozen=True)
class Filters:
    """Which responses count. By default participants who failed the attention checks are left out."""

    include_failed_attention: bool = False

    def describe(self) -> dict:
        statuses = rules.counted_statuses()
        if self.include_failed_attention:
            statuses.append(Session.Status.FAILED_ATTENTION)
        return {
            "items": "rated items only (practice, gold and trapping items left out)",
            "sessions": [str(s) for s in statuses],
            "failed_attention": "included" if self.include_failed_attention else "excluded",
        }

    def statuses(self) -> list[str]:
        return self.describe()["sessions"]


@dataclass
class ItemInfo:
    ids: np.ndarray  # (n_items,)
    first_system: list[str]
    second_system: list[str]  # "" unless preference
    emotion: list[str]
    condition: list[str]
    sentence: list[str]


@dataclass
class ResponseTable:
    """Responses of one study, as parallel arrays (one entry per response)."""

    kind: str
    answers: tuple[str, ...]  # the canonical answers; ``answer`` holds indices into this
    items: ItemInfo
    item: np.ndarray = field(default_factory=lambda: np.zeros(0, int))  # index into items
    session: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    answer: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    swapped: np.ndarray = field(default_factory=lambda: np.zeros(0, bool))

    @property
    def n(self) -> int:
        return len(self.answer)


def item_info(study: Study) -> ItemInfo:
    rows = list(
        Item.objects.filter(study=study, role=Item.Role.TEST)
        .order_by("id")
        .values_list("id", "first__system__slug", "second__system__slug", "emotion", "condition", "sentence__key")
    )
    return ItemInfo(
        ids=np.array([r[0] for r in rows], int),
        first_system=[r[1] for r in rows],
        second_system=[r[2] or "" for r in rows],
        emotion=[r[3] for r in rows],
        condition=[r[4] for r in rows],
        sentence=[r[5] or "" for r in rows],
    )


def load_table(study: Study, filters: Filters | None = None) -> ResponseTable:
    """Every counted response of ``study`` under ``filters``, in the order they were given."""
    filters = filters or Filters()
    kind = kind_of(study)
    answers = tuple(kind.all_canonical_answers())
    if len(answers) > 15:  # the answer code is 4 bits of the packed column (15: none of them)
        raise ValueError(f"a {kind.name} study has {len(answers)} answers; the loader codes at most 15")
    items = item_info(study)
    statuses = filters.statuses()
    response_id, session, packed = _response_rows(study.pk, statuses, answers)
    if len(response_id) == 0:
        return ResponseTable(kind.name, answers, items)
    # Arrival order (the confidence sequences read the responses as they came in).
    order = np.argsort(response_id, kind="stable")
    session, packed = session[order], packed[order]
    item_id, swapped, code = packed >> 5, (packed >> 4) & 1, packed & 15
    # Items of other roles (practice, attention checks) map to -1 and are dropped, and so are
    # answers that are not the kind's (code 15).
    lookup = np.full(max(int(item_id.max()), int(items.ids.max(initial=0))) + 1, -1)
    lookup[items.ids] = np.arange(len(items.ids))
    position = lookup[item_id]
    keep = (position >= 0) & (code < len(answers))
    return ResponseTable(
        kind=kind.name,
        answers=answers,
        items=items,
        item=position[keep],
        session=session[keep],
        answer=code[keep],
        swapped=swapped[keep].astype(bool),
    )


def _response_query(vendor: str, n_answers: int, n_statuses: int) -> tuple[list[str], str]:
    """The three columns (response id, session id, item id * 32 + swapped * 16 + answer code) and
    the FROM ... WHERE of the study's responses from sessions in the given statuses.

    A response exists only for an answered assignment, and only pending assignments are ever
    withdrawn, so the responses are the answered, kept assignments (``rules.answered``) without
    reading the assignments: the response's own copies of study, session, item and side, read
    through its covering index, joined to the study's sessions for their status. The table names
    are the models' own and every value a query parameter."""
    sessions, responses = Session._meta.db_table, Response._meta.db_table
    code = " ".join(f"WHEN %s THEN {i}" for i in range(n_answers))
    swapped = "r.swapped::int" if vendor == "postgresql" else "r.swapped"
    columns = ["r.id", "r.session_id", f"r.item_id * 32 + {swapped} * 16 + (CASE r.canonical {code} ELSE 15 END)"]
    rest = (
        f"FROM {responses} r JOIN {sessions} s ON s.id = r.session_id "
        f"WHERE r.study_id = %s AND s.study_id = %s AND s.status IN ({', '.join(['%s'] * n_statuses)})"
    )
    return columns, rest


def _response_rows(study_id: int, statuses: list[str], answers: tuple[str, ...]) -> tuple[np.ndarray, ...]:
    """The rows of ``_response_query`` as three int64 arrays, without a Python object per row.

    A million rows as Python tuples took 2.5-4 s before numpy saw them, and so did a binary COPY
    (one message, so one Python iteration, per row). So the database packs the rows itself: on
    PostgreSQL each row as three big-endian int8 (``int8send``) concatenated into one bytea, on
    SQLite as one string of numbers (``group_concat``); numpy reads either in one call. Any
    other database goes through the cursor.
    """
    params = [*answers, study_id, study_id, *statuses]
    vendor = connection.vendor
    columns, rest = _response_query(vendor, len(answers), len(statuses))
    if vendor == "postgresql":
        flat = _packed_by_postgresql(study_id, columns, rest, params)
    elif vendor == "sqlite":
        joined = " || ',' || ".join(f"({column})" for column in columns)
        with connection.cursor() as cursor:
            cursor.execute(f"SELECT group_concat({joined}, ',') {rest}", params)
            text = cursor.fetchone()[0]
        flat = np.fromstring(text, dtype=np.int64, sep=",") if text else np.zeros(0, np.int64)
    else:
        with connection.cursor() as cursor:
            cursor.execute(f"SELECT {', '.join(columns)} {rest}", params)
            flat = np.array(cursor.fetchall(), dtype=np.int64).ravel()
    rows = flat.reshape(-1, 3)
    return rows[:, 0], rows[:, 1], rows[:, 2]


def _packed_by_postgresql(study_id: int, columns: list[str], rest: str, params: list) -> np.ndarray:
    """The rows' int8 values in one flat array, read as one bytea per block of response ids.

    The blocks keep each value far below PostgreSQL's 1 GB limit for one (a GROUP BY would do
    it in one query, but sorted a million rows on disk first: 0.6 s more)."""
    packed = " || ".join(f"int8send(({column})::int8)" for column in columns)
    sql = f"SELECT string_agg({packed}, ''::bytea) {rest} AND r.id >= %s AND r.id < %s"
    blocks = []
    span = Response.objects.filter(study_id=study_id).aggregate(first=Min("id"), last=Max("id"))
    first, last = span["first"], span["last"]
    with connection.cursor() as cursor:
        for start in range(first or 0, (last or -1) + 1, _IDS_PER_BLOCK):
            cursor.execute(sql, [*params, start, start + _IDS_PER_BLOCK])
            (block,) = cursor.fetchone()
            if block is not None:
                blocks.append(bytes(block))
    return np.frombuffer(b"".join(blocks), dtype=">i8").astype(np.int64)


_IDS_PER_BLOCK = 1 << 22  # at most 96 MiB of packed rows in one value
