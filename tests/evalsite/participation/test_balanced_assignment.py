"""Least-filled assignment and left/right counterbalancing under drop-outs, on a simulated clock."""

from __future__ import annotations

import datetime as dt
import heapq
from collections import Counter

import numpy as np
import pytest

from evalsite.core.errors import Conflict
from evalsite.participation import assignment as alloc
from evalsite.participation import services
from evalsite.participation.models import Assignment, Session
from evalsite.studies.models import Item
from tests.evalsite.factories import add_stimuli, create_study

pytestmark = pytest.mark.django_db
T0 = dt.datetime(2026, 12, 1, 9, 0, tzinfo=dt.UTC)


def simulate(study, n_participants: int, rng: np.random.Generator) -> Counter:
    """Participants arrive every 40 s and answer an item every 25 s. A third of the first 45 drop
    out after 0-2 answers; a few others leave for twice the reservation time-out and come back."""
    outcomes = Counter()
    events = []  # (time, order, participant, action)
    for i in range(n_participants):
        heapq.heappush(events, (i * 40.0, i, i, "arrive"))
    plans, sessions, counter = {}, {}, n_participants
    while events:
        t, _, who, action = heapq.heappop(events)
        now = T0 + dt.timedelta(seconds=t)
        if action == "arrive":
            try:
                sessions[who] = services.session_start(
                    study=study, participant_id=f"p{who}", consent=True, now=now, seed=who
                ).session
            except Conflict as refused:
                outcomes[refused.code] += 1
                continue
            drops = who < 45 and rng.random() < 1 / 3
            plans[who] = {
                "drop_after": int(rng.integers(0, 3)) if drops else None,
                "away": not drops and rng.random() < 0.1,
                "answered": 0,
            }
            action = "next"
        session = Session.objects.get(pk=sessions[who].pk)
        plan = plans[who]
        if action == "next":
            if plan["drop_after"] is not None and plan["answered"] >= plan["drop_after"]:
                outcomes["dropped"] += 1
                continue
            current = services.current_assignment(session, now=now)
            if current is None:
                completion = services.session_complete(session=session, now=now)
                outcomes[completion.status] += 1
                continue
            delay = 25.0
            if plan["away"] and plan["answered"] == 1:
                plan["away"] = False
                delay += 2 * study.reservation_timeout  # leaves with the item on screen
            counter += 1
            heapq.heappush(events, (t + delay, counter, who, ("answer", current.item_id)))
        else:
            _, item_id = action
            durations = {"left": 1.0, "right": 1.0}
            try:
                services.response_record(
                    session=session,
                    item=item_id,
                    answer=str(rng.choice(["left", "right", "none"])),
                    response_ms=25_000,
                    played=durations,
                    now=now,
                )
                plan["answered"] += 1
            except Conflict as lost:
                assert lost.code == "reservation_expired", lost.message
                outcomes["place_lost"] += 1
            counter += 1
            heapq.heappush(events, (t + 0.5, counter, who, "next"))
    return outcomes


def test_sixty_participants_with_drop_outs_fill_every_item_exactly_and_balance_the_order(clip_library, media_root):
    systems = ["base", "decomp", "full"]
    add_stimuli(clip_library, systems=systems, sentences=["s1", "s2"], emotions=["happy", "sad"], seconds=1.0)
    study = create_study(
        kind="preference",
        systems=systems,
        sentences=["s1", "s2"],
        emotions=["happy", "sad"],
        ratings_per_item=6,
        items_per_participant=4,
        reservation_timeout=300,
    )
    outcomes = simulate(study, 60, np.random.default_rng(5))
    # The run had drop-outs and returners whose places had gone, and it filled up.
    assert outcomes["dropped"] >= 5, outcomes
    assert outcomes["completed"] >= 18, outcomes
    assert outcomes["place_lost"] >= 1 and outcomes["study_full"] >= 1, outcomes
    items = list(study.items.filter(role=Item.Role.TEST))
    assert len(items) == 12
    for item in items:
        complete = Assignment.objects.filter(item=item, answered__isnull=False, withdrawn=False)
        assert complete.count() == item.target_ratings == 6, (item, complete.count())
        swapped = complete.filter(swapped=True).count()
        assert abs(swapped - (complete.count() - swapped)) <= 1, (item, swapped)
        # The counters the allocator reads agree with a count of the responses themselves.
        item.refresh_from_db()
        counted = Assignment.objects.filter(alloc.counted(), item=item)
        assert (item.complete_ratings, item.complete_swapped) == (counted.count(), counted.filter(swapped=True).count())
    # Each pair of systems, over its items, is shown equally often in each order (within one per item).
    by_pair = Counter()
    for a in Assignment.objects.filter(item__study=study, answered__isnull=False, withdrawn=False).select_related(
        "item__first__system", "item__second__system"
    ):
        by_pair[(a.item.first.system.slug, a.item.second.system.slug, a.swapped)] += 1
    for first, second in [("base", "decomp"), ("base", "full"), ("decomp", "full")]:
        assert abs(by_pair[(first, second, True)] - by_pair[(first, second, False)]) <= 4


def test_new_participants_get_the_least_filled_items(clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=["a", "b", "c", "d"], emotions=["sad"])
    study = create_study(
        kind="realism",
        systems=["full"],
        sentences=["a", "b", "c", "d"],
        emotions=["sad"],
        ratings_per_item=3,
        items_per_participant=2,
    )
    first = services.session_start(study=study, participant_id="one", consent=True, now=T0, seed=1).session
    second = services.session_start(study=study, participant_id="two", consent=True, now=T0, seed=2).session
    items_one = set(first.assignments.values_list("item_id", flat=True))
    items_two = set(second.assignments.values_list("item_id", flat=True))
    # The first participant's reservations count: the second gets the two untouched items.
    assert items_one.isdisjoint(items_two) and len(items_one | items_two) == 4


def test_reservations_expire_and_places_return(clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=["a"], emotions=["sad"])
    study = create_study(
        kind="realism",
        systems=["full"],
        sentences=["a"],
        emotions=["sad"],
        ratings_per_item=1,
        items_per_participant=1,
        reservation_timeout=60,
    )
    services.session_start(study=study, participant_id="holder", consent=True, now=T0)
    with pytest.raises(Conflict) as full:
        services.session_start(study=study, participant_id="early", consent=True, now=T0 + dt.timedelta(seconds=30))
    assert full.value.code == "study_full"
    late = services.session_start(
        study=study, participant_id="late", consent=True, now=T0 + dt.timedelta(seconds=61)
    ).session
    assert late.assignments.count() == 1


def test_the_order_is_reproducible_from_the_recorded_seed(clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=list("abcdef"), emotions=["sad"])
    spec = {
        "kind": "realism",
        "systems": ["full"],
        "sentences": list("abcdef"),
        "emotions": ["sad"],
        "items_per_participant": 6,
    }
    orders = []
    for slug in ("order-1", "order-2"):
        study = create_study(slug=slug, **spec)
        session = services.session_start(study=study, participant_id="same", consent=True, now=T0, seed=99).session
        orders.append([a.item.sentence.key for a in session.assignments.order_by("position")])
    assert orders[0] == orders[1] and sorted(orders[0]) == list("abcdef") and orders[0] != list("abcdef")


def _reference_choice(fills: list[alloc.Fill], count, rng, exclude=frozenset()):
    """The allocator's rule written out over Fill objects: items with room, lowest fill first,
    ties broken by one seeded draw per candidate in item order."""
    candidates = [f for f in fills if f.room > 0 and f.item_id not in exclude]
    tiebreak = rng.random(len(candidates))
    order = sorted(range(len(candidates)), key=lambda i: (candidates[i].fill, tiebreak[i]))
    return [candidates[i] for i in order[:count]]


@pytest.mark.django_db(False)
@pytest.mark.parametrize("seed", range(20))
def test_choice_over_arrays_matches_the_rule_over_items(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 300))
    target = rng.integers(1, 6, n)
    complete = rng.integers(0, 6, n)  # some items over or at their target: no room
    reserved = rng.integers(0, 3, n)
    swapped = rng.integers(0, 3, n)
    item_id = np.cumsum(rng.integers(1, 4, n))
    fills = alloc.Fills(item_id, target, complete, reserved, swapped)
    as_items = [fills.at(i) for i in range(n)]
    exclude = set(rng.choice(item_id, size=min(n, 5), replace=False).tolist()) if seed % 2 else set()
    count = int(rng.integers(1, 12))
    chosen = alloc.choose_items(fills, count, np.random.default_rng(seed + 100), exclude=exclude)
    expected = _reference_choice(as_items, count, np.random.default_rng(seed + 100), exclude)
    assert chosen == expected
    assert all(f.room > 0 and f.item_id not in exclude for f in chosen)


def test_item_fills_count_live_reservations_per_item(clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=list("abcde"), emotions=["sad"])
    study = create_study(
        kind="realism",
        systems=["full"],
        sentences=list("abcde"),
        emotions=["sad"],
        ratings_per_item=4,
        items_per_participant=2,
    )
    for i in range(3):
        services.session_start(study=study, participant_id=f"p{i}", consent=True, now=T0, seed=i)
    fills = alloc.item_fills(study, T0)
    rated = Item.objects.filter(study=study, role=Item.Role.TEST)
    assert list(fills.item_id) == sorted(rated.values_list("id", flat=True))
    live = Counter(
        Assignment.objects.filter(session__study=study, item__role=Item.Role.TEST).values_list("item_id", flat=True)
    )
    assert [int(n) for n in fills.reserved] == [live.get(int(i), 0) for i in fills.item_id]
    assert fills.reserved.sum() == 6 and (fills.complete == 0).all()
    # Leaving one session out removes exactly its two reservations.
    first = Session.objects.get(study=study, participant_id="p0")
    without = alloc.item_fills(study, T0, exclude_session=first)
    assert fills.reserved.sum() - without.reserved.sum() == 2


def test_last_seen_lags_by_at_most_the_touch_lag(clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=list("ab"), emotions=["sad"])
    study = create_study(
        kind="realism", systems=["full"], sentences=list("ab"), emotions=["sad"], reservation_timeout=600
    )
    session = services.session_start(study=study, participant_id="p", consent=True, now=T0, seed=1).session
    lag = min(services.MAX_TOUCH_LAG, dt.timedelta(seconds=services.TOUCH_LAG * 600))
    assert lag == dt.timedelta(seconds=10)
    services.current_assignment(session, now=T0)  # the first showing is written (Session.first_served)
    assert Session.objects.get(pk=session.pk).first_served == T0
    services.current_assignment(session, now=T0 + lag / 2)
    assert Session.objects.get(pk=session.pk).last_seen == T0  # recent enough: not rewritten
    services.current_assignment(session, now=T0 + lag)
    assert Session.objects.get(pk=session.pk).last_seen == T0 + lag
    # A short time-out shortens the lag with it: 5% of 60 s.
    study.reservation_timeout = 60
    study.save()
    session = Session.objects.select_related("study").get(pk=session.pk)
    services.current_assignment(session, now=T0 + lag + dt.timedelta(seconds=3))
    assert Session.objects.get(pk=session.pk).last_seen == T0 + lag + dt.timedelta(seconds=3)
