"""A study's responses as arrays: one query for the responses, one for the items.

Analysis runs on these arrays (numpy counting), so a million responses take seconds, and the
statistics can be tested on arrays built by hand without a database.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from evalsite.participation.models import Response, Session
from evalsite.studies.kinds import kind_of
from evalsite.studies.models import Item, Study


@dataclass(frozen=True)
class Filters:
    """Which responses count. By default participants who failed the attention checks are left out."""

    include_failed_attention: bool = False

    def describe(self) -> dict:
        statuses = [Session.Status.ACTIVE, Session.Status.COMPLETED]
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

    def index(self) -> dict[int, int]:
        return {int(item): i for i, item in enumerate(self.ids)}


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
    position = items.index()
    statuses = filters.statuses()
    rows = list(
        Response.objects.filter(
            assignment__item__study=study,
            assignment__item__role=Item.Role.TEST,
            assignment__withdrawn=False,
            assignment__session__status__in=statuses,
        )
        .order_by("id")
        .values_list("assignment__item_id", "assignment__session_id", "assignment__swapped", "canonical")
    )
    code = {answer: i for i, answer in enumerate(answers)}
    if not rows:
        return ResponseTable(kind.name, answers, items)
    item_ids, session_ids, swapped, canonical = zip(*rows, strict=True)
    return ResponseTable(
        kind=kind.name,
        answers=answers,
        items=items,
        item=np.fromiter((position[i] for i in item_ids), int, len(rows)),
        session=np.fromiter(session_ids, int, len(rows)),
        answer=np.fromiter((code[c] for c in canonical), int, len(rows)),
        swapped=np.fromiter(swapped, bool, len(rows)),
    )
