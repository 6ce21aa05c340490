"""Study-design aids: how many ratings a study needs (power), and what its analysis would look like
with simulated raters of stated behaviour (dry run)."""

from __future__ import annotations

import datetime as dt

import numpy as np
from scipy import stats
from statsmodels.stats.power import TTestIndPower

from evalsite.studies.kinds import kind_of
from synthesis import EMOTIONS

MAX_N = 100_000


def binomial_power(n: int, p: float, alpha: float = 0.05) -> float:
    """Power of the two-sided exact binomial test of 0.5 with ``n`` decisive votes when the true
    share of votes for the first system is ``p``."""
    k = np.arange(n + 1)
    # The rejection region of scipy's two-sided test: outcomes at most as likely as the observed one.
    null = stats.binom.pmf(k, n, 0.5)
    p_values = np.array([null[null <= null[i] * (1 + 1e-7)].sum() for i in range(n + 1)])
    return float(stats.binom.pmf(k[p_values <= alpha], n, p).sum())


def preference_votes_needed(split: float, *, tie_share: float = 0.0, alpha: float = 0.05, power: float = 0.8) -> dict:
    """Votes per pair to detect a ``split`` (share of decisive votes for one system, e.g. 0.6) with
    the exact binomial test, when ``tie_share`` of all votes say "no preference"."""
    if not 0.5 < split < 1:
        raise ValueError(f"split={split} must be between 0.5 and 1 (the share of decisive votes for one system)")
    if not 0 <= tie_share < 1:
        raise ValueError(f"tie_share={tie_share} must be in [0, 1)")
    # The exact test's power is not monotone in n (its discreteness): take the smallest n from
    # which it stays above the target, found by a search then a check of the next 20 values.
    n = 2
    while n < MAX_N and binomial_power(n, split, alpha) < power:
        n = int(n * 1.25) + 1
    low = max(n // 2, 2)
    for candidate in range(low, n + 1):
        if all(binomial_power(m, split, alpha) >= power for m in range(candidate, candidate + 20)):
            n = candidate
            break
    return {
        "decisive_votes": n,
        "total_votes": int(np.ceil(n / (1 - tie_share))),
        "power": round(binomial_power(n, split, alpha), 4),
    }


def realism_raters_needed(difference: float, sd: float, *, alpha: float = 0.05, power: float = 0.8) -> dict:
    """Ratings per system to detect a difference in mean score (two-sided t test, equal groups)."""
    if difference <= 0 or sd <= 0:
        raise ValueError(f"difference={difference} and sd={sd} must be positive")
    n = TTestIndPower().solve_power(effect_size=difference / sd, alpha=alpha, power=power, alternative="two-sided")
    return {"ratings_per_system": int(np.ceil(n)), "effect_size": round(difference / sd, 4)}


def recognition_ratings_needed(rate: float, half_width: float, *, alpha: float = 0.05) -> dict:
    """Ratings per condition for a Wilson interval no wider than +-``half_width`` at ``rate``."""
    if not 0 < rate < 1 or not 0 < half_width < 0.5:
        raise ValueError(f"rate={rate} must be in (0, 1) and half_width={half_width} in (0, 0.5)")
    z = stats.norm.ppf(1 - alpha / 2)
    n = 1
    while n < MAX_N:
        half = z * np.sqrt(rate * (1 - rate) / n + z * z / (4 * n * n)) / (1 + z * z / n)
        if half <= half_width:
            break
        n += 1 if n < 100 else max(n // 100, 1)
    return {"ratings": n, "chance": round(1 / len(EMOTIONS), 4)}


def simulate_raters(study, behaviour: dict, n_raters: int, *, seed: int = 0) -> dict:
    """Fill ``study`` (a copy made for the dry run) with simulated raters through the real services.

    behaviour:
      preference: {"strengths": {system: log-strength}, "ties": nu}  (Davidson's model)
      realism: {"means": {system: mean score}, "sd": spread}
      emotion: {"recognition": rate or {condition: rate}}
      all: {"careless": share of raters who answer at random}
    """
    from evalsite.core.errors import Conflict
    from evalsite.participation import services

    rng = np.random.default_rng(seed)
    kind = kind_of(study).name
    now = dt.datetime(2026, 1, 1, tzinfo=dt.UTC)
    outcome = {"started": 0, "completed": 0, "refused": 0}
    for r in range(n_raters):
        now += dt.timedelta(minutes=1)
        try:
            session = services.session_start(
                study=study, participant_id=f"dry-{r}", consent=True, now=now, seed=seed * 100_003 + r
            )
        except Conflict:
            outcome["refused"] += 1
            continue
        outcome["started"] += 1
        session = session.session
        careless = rng.random() < float(behaviour.get("careless", 0.0))
        while (current := services.current_assignment(session, now=now)) is not None:
            item = current.item
            slots = kind_of(study).slot_stimuli(item, swapped=current.swapped)
            played = {slot: stimulus.duration for slot, stimulus in slots}
            now += dt.timedelta(seconds=max(s.duration for _, s in slots) + 2)
            answer = simulated_answer(kind, behaviour, item, current.swapped, careless, rng)
            services.response_record(
                session=session, item=item.pk, answer=answer, response_ms=2000, played=played, now=now
            )
        services.session_complete(session=session, now=now)
        outcome["completed"] += 1
    return outcome


def simulated_answer(kind: str, behaviour: dict, item, swapped: bool, careless: bool, rng) -> str:
    """What a simulated rater of ``behaviour`` answers on screen for ``item`` (shown ``swapped``):
    attention checks passed unless ``careless``, which answers at random."""
    choices = [c.value for c in kind_of(kind).choices]
    if careless:
        return str(rng.choice(choices))
    if item.expected:  # attention checks: an attentive rater passes them
        answer = item.expected[0]
        if kind == "preference":
            return "none" if answer == "none" else ("left" if (answer == "first") != swapped else "right")
        return answer
    if kind == "preference":
        strengths = behaviour.get("strengths", {})
        a, b = np.exp(strengths.get(item.first.system.slug, 0.0)), np.exp(strengths.get(item.second.system.slug, 0.0))
        nu = float(behaviour.get("ties", 0.5))
        tie = nu * np.sqrt(a * b)
        outcome = rng.choice(3, p=np.array([a, b, tie]) / (a + b + tie))
        if outcome == 2:
            return "none"
        return "left" if (outcome == 0) != swapped else "right"
    if kind == "realism":
        mean = behaviour.get("means", {}).get(item.first.system.slug, 3.0)
        return str(int(np.clip(np.round(rng.normal(mean, float(behaviour.get("sd", 1.0)))), 1, 5)))
    recognition = behaviour.get("recognition", 0.7)
    rate = recognition.get(item.condition, 0.7) if isinstance(recognition, dict) else float(recognition)
    if rng.random() < rate:
        return item.emotion
    return str(rng.choice([e for e in EMOTIONS if e != item.emotion]))


def study_copy_for_dry_run(study):
    """A copy of ``study`` and its items under a new slug, for simulated raters only."""
    from django.db import transaction

    from evalsite.studies.models import Item, Study

    with transaction.atomic():
        n = Study.objects.filter(slug__startswith=f"{study.slug}-dry-run-").count() + 1
        copy = Study.objects.get(pk=study.pk)
        copy.pk = None
        copy.slug, copy.title, copy.is_open = f"{study.slug}-dry-run-{n}", f"[dry run {n}] {study.title}", True
        copy.save()
        items = list(Item.objects.filter(study=study))
        for item in items:
            item.pk, item.study = None, copy
        Item.objects.bulk_create(items)
    return copy


DEFAULT_BEHAVIOUR = {
    "preference": {"strengths": {}, "ties": 0.5, "careless": 0.05},
    "realism": {"means": {}, "sd": 1.0, "careless": 0.05},
    "emotion": {"recognition": 0.7, "careless": 0.05},
}
