"""Confidence sequences: the betting CS against a direct computation, its coverage when a study
stops at a moment chosen by looking at the data (where a fixed-sample interval fails), and
studies that stop themselves and send new raters to the undecided pairs."""

from __future__ import annotations

import datetime as dt

import numpy as np
import pytest

from evalsite.analysis.stopping import check_stopping
from evalsite.participation import services
from evalsite.stats import inference, sequential
from evalsite.studies.models import Item, Study
from evalsite.studies.spec import SpecError
from tests.evalsite.factories import bare_stimuli, create_study, record_answers


def _direct_cs(x: np.ndarray, alpha: float, grid: np.ndarray) -> tuple[float, float]:
    """The definition, term by term on a fine grid (no series, no bisection)."""
    t = np.arange(1, len(x) + 1)
    mean = (0.5 + np.cumsum(x)) / (t + 1)
    variance = (0.25 + np.cumsum((x - np.concatenate([[0.5], mean[:-1]])) ** 2)) / (t + 1)
    bets = np.sqrt(2 * np.log(2 / alpha) / (np.concatenate([[0.25], variance[:-1]]) * t * np.log(1 + t)))
    inside = []
    for m in grid:
        up = np.prod(1 + np.minimum(bets, 0.5 / m) * (x - m))
        down = np.prod(1 - np.minimum(bets, 0.5 / (1 - m)) * (x - m))
        inside.append(max(up, down) / 2 < 1 / alpha)
    kept = grid[np.array(inside)]
    return float(kept.min()), float(kept.max())


@pytest.mark.parametrize("n", [30, 400, 3000])
def test_the_betting_cs_agrees_with_its_definition(n):
    rng = np.random.default_rng(n)
    x = rng.random(n) ** 2  # bounded, skewed
    grid = np.linspace(0.0005, 0.9995, 2000)
    low, high = sequential.betting_cs(x)
    direct_low, direct_high = _direct_cs(x, 0.05, grid)
    assert low == pytest.approx(direct_low, abs=1e-3) and high == pytest.approx(direct_high, abs=1e-3)
    assert low < x.mean() < high


def test_no_data_is_the_whole_range_and_more_data_narrows_it():
    assert sequential.betting_cs([]) == (0.0, 1.0)
    rng = np.random.default_rng(0)
    x = (rng.random(4000) < 0.3).astype(float)
    widths = [np.subtract(*sequential.betting_cs(x[:n])[::-1]) for n in (100, 1000, 4000)]
    assert widths[0] > widths[1] > widths[2] > 0
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        sequential.betting_cs([0.5, 1.5])


def test_the_capital_path_says_what_the_interval_holds():
    rng = np.random.default_rng(5)
    x = (rng.random(300) < 0.62).astype(float)
    threshold = np.log(20)
    for n in (10, 80, 300):
        low, high = sequential.betting_cs(x[:n])
        for m in (0.3, 0.5, 0.62, 0.8):
            inside = sequential.log_capital_path(x, m)[n - 1] < threshold
            assert inside == (low <= m <= high) or min(abs(m - low), abs(m - high)) < 1e-6


def test_coverage_holds_when_a_study_stops_as_soon_as_it_looks_decided():
    """1,000 simulated preference pairs, looked at after every vote and stopped the first time the
    interval excludes 0.5 (or at 400 votes): the CS still covers the true share in >= 95% of them.
    The fixed-sample Wilson interval, stopped by the same rule, fails that when there is no
    difference: its false decisions far exceed 5%."""
    rng = np.random.default_rng(2023)
    threshold = np.log(1 / 0.05)
    for p in (0.5, 0.6, 0.7):
        covered = 0
        for _ in range(1000):
            x = (rng.random(400) < p).astype(float)
            excludes_half = np.flatnonzero(sequential.log_capital_path(x, 0.5) >= threshold)
            stop = excludes_half[0] if len(excludes_half) else len(x) - 1  # data-dependent
            covered += sequential.log_capital_path(x, p)[stop] < threshold
        assert covered / 1000 >= 0.95, (p, covered)
    # The same rule on a fixed-sample interval (Wilson), with no difference to find.
    false_decisions = 0
    n = np.arange(1, 401)
    for _ in range(1000):
        x = (rng.random(400) < 0.5).astype(float)
        low, high = inference.proportion_ci(np.cumsum(x), n)
        false_decisions += bool(((low > 0.5) | (high < 0.5))[19:].any())  # from the 20th vote on
    assert false_decisions / 1000 > 0.15


pytestmark = pytest.mark.django_db

NOW = dt.datetime(2026, 12, 1, tzinfo=dt.UTC)


def _preference_study(**stopping):
    bare_stimuli(systems=["base", "full", "original"], sentences=["a", "b"], emotions=["happy"])
    return create_study(
        kind="preference",
        systems=["base", "full", "original"],
        sentences=["a", "b"],
        emotions=["happy"],
        ratings_per_item=400,
        items_per_participant=2,
        stopping=stopping,
    )


def _answers(study, share_first: dict[tuple[str, str], float], n: int, seed=0):
    rng = np.random.default_rng(seed)
    out = {}
    for item in Item.objects.filter(study=study, role="test").select_related("first__system", "second__system"):
        p = share_first[(item.first.system.slug, item.second.system.slug)]
        out[item.pk] = ["first" if rng.random() < p else "second" for _ in range(n)]
    return out


def test_a_study_stops_itself_once_every_pair_is_decided():
    study = _preference_study(rule="decided")
    shares = {("base", "full"): 0.15, ("base", "original"): 0.1, ("full", "original"): 0.2}
    record_answers(study, _answers(study, shares, 4), prefix="few")
    assert check_stopping(study) is None and Study.objects.get(pk=study.pk).is_open
    record_answers(study, _answers(study, shares, 150, seed=1), prefix="many")
    reason = check_stopping(study)
    stopped = Study.objects.get(pk=study.pk)
    assert "every one of the 3 pairs is decided" in reason
    assert not stopped.is_open and stopped.stopped_at is not None and stopped.stopped_reason == reason
    with pytest.raises(services.Conflict, match="closed"):
        services.session_start(study=stopped, participant_id="late", consent=True, now=NOW)


def test_adaptive_assignment_sends_new_raters_to_the_undecided_pair(django_capture_on_commit_callbacks):
    study = _preference_study(rule="decided", adaptive=True)
    # base/full and base/original are clear; full/original is close to even.
    shares = {("base", "full"): 0.1, ("base", "original"): 0.1, ("full", "original"): 0.5}
    record_answers(study, _answers(study, shares, 120), prefix="r")
    # A participant finishing triggers the check (after the commit, through the signal).
    session = services.session_start(study=study, participant_id="p", consent=True, now=NOW).session
    clock = NOW
    while (current := services.current_assignment(session, now=clock)) is not None:
        played = {"left": 2.0, "right": 2.0}
        clock += dt.timedelta(seconds=30)
        services.response_record(
            session=session, item=current.item.pk, answer="none", response_ms=900, played=played, now=clock
        )
    with django_capture_on_commit_callbacks(execute=True):
        services.session_complete(session=session, now=NOW + dt.timedelta(minutes=5))
    study.refresh_from_db()
    undecided = set(
        Item.objects.filter(study=study, first__system__slug="full", second__system__slug="original").values_list(
            "id", flat=True
        )
    )
    assert study.is_open and study.settled_items and not set(study.settled_items) & undecided
    newcomer = services.session_start(study=study, participant_id="new", consent=True, now=NOW).session
    rated = set(newcomer.assignments.filter(item__role="test").values_list("item_id", flat=True))
    assert rated and rated <= undecided


@pytest.mark.parametrize(
    ("stopping", "message"),
    [
        ({"rule": "soon"}, "'soon' is not one of"),
        ({"rule": "precision"}, "half-width"),
        ({"rule": "precision", "precision": -1}, "half-width"),
        ({"rule": "decided", "adaptive": "yes"}, "'adaptive' must be true or false"),
        ({"rule": "decided", "when": 1}, "'stopping' must be an object"),
    ],
)
def test_bad_stopping_rules_are_refused_with_a_message(stopping, message):
    with pytest.raises(SpecError, match=message):
        _preference_study(**stopping)
