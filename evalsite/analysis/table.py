"""A study's responses as arrays: one query for the responses, one for the items.

Analysis runs on these arrays (numpy counting), so a million responses take seconds, and the
statistics can be tested on arrays built by hand without a database.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from django.db import connection

from evalsite.participation import rules
from evalsite.participation.models import Assignment, Response, Session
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
    """Every counted response of ``study`` under ``filters``."""
    filters = filters or Filters()
    kind = kind_of(study)
    answers = tuple(kind.all_canonical_answers())
    items = item_info(study)
    statuses = filters.statuses()
    rows = _response_rows(study.pk, statuses, answers)
    if len(rows) == 0:
        return ResponseTable(kind.name, answers, items)
    # Items of other roles (practice, attention checks) map to -1 and are dropped.
    lookup = np.full(max(int(rows[:, 0].max()), int(items.ids.max(initial=0))) + 1, -1)
    lookup[items.ids] = np.arange(len(items.ids))
    position = lookup[rows[:, 0]]
    keep = (position >= 0) & (rows[:, 3] >= 0)
    return ResponseTable(
        kind=kind.name,
        answers=answers,
        items=items,
        item=position[keep],
        session=rows[keep, 1],
        answer=rows[keep, 3],
        swapped=rows[keep, 2].astype(bool),
    )


def _response_rows(study_id: int, statuses: list[str], answers: tuple[str, ...]) -> np.ndarray:
    """(item, session, swapped, answer code) of the study's answered, not withdrawn assignments.

    Raw SQL, all integers: the ORM's joins and per-row conversion take about 6 s for a million
    responses, this about 1.5 s (the answer is coded in SQL, so the rows convert to one int64
    array in C). Walking from the study's sessions keeps to the study's rows. The table names are
    the models' own; every value is a query parameter.
    """
    sessions, assignments, responses = Session._meta.db_table, Assignment._meta.db_table, Response._meta.db_table
    code = " ".join(f"WHEN %s THEN {i}" for i in range(len(answers)))
    sql = (
        f"SELECT a.item_id, a.session_id, a.swapped, CASE r.canonical {code} ELSE -1 END "  # noqa: S608
        f"FROM {sessions} s JOIN {assignments} a ON a.session_id = s.id "
        f"JOIN {responses} r ON r.assignment_id = a.id "
        f"WHERE s.study_id = %s AND {rules.answered_sql('a')} AND s.status IN ({', '.join(['%s'] * len(statuses))})"
    )
    with connection.cursor() as cursor:
        cursor.execute(sql, [*answers, study_id, *statuses])
        return np.array(cursor.fetchall(), dtype=np.int64).reshape(-1, 4)
