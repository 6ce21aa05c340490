"""Balanced assignment: least-filled first, live reservations held, left/right counterbalanced.

An item's *fill* is its complete ratings (answered, by a participant who has not failed the
attention checks) plus its live reservations (unanswered assignments of sessions seen within the
study's reservation time-out). New participants get the items with the lowest fill that still
have room; ties are broken by the participant's seeded generator. Because a reservation holds a
place until it expires, and every answer re-checks the quota when its reservation had lapsed,
no item ends with more complete ratings than its target, and drop-outs free their places.
"""

from __future__ import annotations

import datetime as dt
from dataclasses import dataclass

import numpy as np
from django.conf import settings
from django.db.models import Q

from evalsite.participation import rows, rules
from evalsite.participation.models import Assignment, Session
from evalsite.studies.models import Item, Study


@dataclass(frozen=True)
class LiveWindow:
    """Sessions seen after ``since`` still hold their reservations; those never shown an item
    only if seen after ``provisional_since``."""

    since: dt.datetime
    provisional_since: dt.datetime


def provisional_seconds(study: Study) -> int:
    return min(settings.EVALSITE_PROVISIONAL_RESERVATION, study.reservation_timeout)


def live_window(study: Study, now: dt.datetime) -> LiveWindow:
    return LiveWindow(
        now - dt.timedelta(seconds=study.reservation_timeout), now - dt.timedelta(seconds=provisional_seconds(study))
    )


def lapsed(session: Session, now: dt.datetime) -> bool:
    """Whether ``session``'s reservations have lapsed (it was away too long, or it never loaded an
    item within the provisional time)."""
    window = live_window(session.study, now)
    if session.last_seen <= window.since:
        return True
    return session.first_served is None and session.last_seen <= window.provisional_since


def counted(prefix: str = "") -> Q:
    """Assignments that count as complete ratings (a positive condition: in a conditional
    aggregate over a multi-valued relation a negation would turn into a subquery)."""
    return rules.answered_q(prefix) & Q(**{f"{prefix}session__status__in": rules.counted_statuses()})


def reserving(study: Study, now: dt.datetime, prefix: str = "") -> Q:
    """Unanswered assignments whose session is active and was seen within the time-out (within
    the provisional time, for a session never shown an item)."""
    window = live_window(study, now)
    return rules.pending_q(prefix) & rules.live_session_q(window.since, window.provisional_since, f"{prefix}session__")


@dataclass(frozen=True)
class Fill:
    item_id: int
    target: int
    complete: int
    reserved: int
    swapped: int  # of complete + reserved, how many show the second stimulus on the left

    @property
    def fill(self) -> int:
        return self.complete + self.reserved

    @property
    def room(self) -> int:
        return self.target - self.fill


@dataclass(frozen=True)
class Fills:
    """The fills of all of a study's rated items, as arrays of shape (n_items,), in item order.

    Session starts read every item under the study's lock, so this is kept as arrays: building a
    ``Fill`` per item and sorting them in Python was most of a start's time at 2,000 items.
    """

    item_id: np.ndarray
    target: np.ndarray
    complete: np.ndarray
    reserved: np.ndarray
    swapped: np.ndarray

    def at(self, index: int) -> Fill:
        return Fill(
            int(self.item_id[index]),
            int(self.target[index]),
            int(self.complete[index]),
            int(self.reserved[index]),
            int(self.swapped[index]),
        )


def item_fills(study: Study, now: dt.datetime, *, exclude_session: Session | None = None) -> Fills:
    """The fill of every rated (test) item of ``study``, leaving one session's reservations out.

    Live reservations are read before the items' complete-rating counters: an answer committed
    in between is then counted twice (reserved and complete), never missed, so the allocator can
    under-assign by one for a moment but never over-assign.
    """
    live, items = rows.item_fill_rows(study, live_window(study, now), exclude_session)
    live = np.array(live, dtype=np.int64).reshape(-1, 3)
    item_id, target, complete, swapped = np.array(items, dtype=np.int64).reshape(-1, 4).T
    reserved, reserved_swapped = np.zeros(len(item_id), np.int64), np.zeros(len(item_id), np.int64)
    if len(live):
        # Items are in id order, so each reserved item's row is found by binary search; the
        # fixed items' reservations find none and are dropped.
        where = np.searchsorted(item_id, live[:, 0])
        known = (where < len(item_id)) & (item_id[np.minimum(where, len(item_id) - 1)] == live[:, 0])
        reserved[where[known]] = live[known, 1]
        reserved_swapped[where[known]] = live[known, 2]
    return Fills(item_id, target, complete, reserved, swapped + reserved_swapped)


def choose_items(fills: Fills, count: int, rng: np.random.Generator, *, exclude: set[int] = frozenset()) -> list[Fill]:
    """The ``count`` items with room and the lowest fill; random among equals."""
    fill = fills.complete + fills.reserved
    open_ = fill < fills.target
    if exclude:
        open_ &= ~np.isin(fills.item_id, np.fromiter(exclude, np.int64, len(exclude)))
    candidates = np.flatnonzero(open_)
    tiebreak = rng.random(len(candidates))
    # Lowest fill first, the seeded draw breaking ties (np.lexsort sorts by its last key first).
    order = np.lexsort((tiebreak, fill[candidates]))[:count]
    return [fills.at(int(candidates[i])) for i in order]


def choose_swapped(fill: Fill, rng: np.random.Generator) -> bool:
    """The less-shown screen order of a preference item; a coin toss when both are even."""
    straight = fill.fill - fill.swapped
    if fill.swapped != straight:
        return fill.swapped < straight
    return bool(rng.random() < 0.5)


def has_room(assignment: Assignment, now: dt.datetime) -> bool:
    """Whether a test item still has a place for this session, others' live reservations counted."""
    study = assignment.session.study
    others_reserving = (
        Assignment.objects.filter(item_id=assignment.item_id)
        .exclude(session=assignment.session)
        .filter(reserving(study, now))
    )
    reserved = others_reserving.count()
    complete = Item.objects.filter(pk=assignment.item_id).values_list("complete_ratings", flat=True).get()
    return complete + reserved < assignment.item.target_ratings
