"""Power calculations against independent computations, and the dry run end to end."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats as sps

from evalsite.analysis import design
from evalsite.analysis.results import results_build
from evalsite.stats import power
from evalsite.studies.models import Study
from evalsite.tasks import kind_of
from tests.evalsite.factories import bare_stimuli, create_study

pytestmark = pytest.mark.django_db


@pytest.mark.slow
def test_binomial_power_by_simulation(rng):
    n, p = 80, 0.65
    draws = rng.binomial(n, p, 4000)
    rejected = np.mean([sps.binomtest(int(k), n, 0.5).pvalue <= 0.05 for k in draws])
    assert power.binomial_power(n, p) == pytest.approx(rejected, abs=0.025)


def test_preference_votes_needed_reaches_the_power_from_there_on():
    result = power.preference_votes_needed(0.6, tie_share=0.2)
    n = result["decisive_votes"]
    assert all(power.binomial_power(m, 0.6) >= 0.8 for m in range(n, n + 20))
    assert power.binomial_power(n - 10, 0.6) < 0.8
    # The normal approximation for one proportion, ((z_a sqrt(.25) + z_b sqrt(p q)) / (p - .5))^2 ~ 194,
    # is a little optimistic: the exact test is conservative, and its power zig-zags with n.
    approx = ((1.959964 * 0.5 + 0.841621 * np.sqrt(0.24)) / 0.1) ** 2
    assert approx < n < 1.12 * approx
    assert result["total_votes"] == int(np.ceil(n / 0.8))
    with pytest.raises(ValueError, match=r"split=0\.4"):
        power.preference_votes_needed(0.4)


def _rejected_by_scipy(n: int, alpha: float = 0.05) -> list[int]:
    """The counts that scipy's own two-sided binomial test rejects, outcome by outcome (independent
    of the cdf-based rejection region in evalsite.stats.power). The null is symmetric, so only the
    lower half is asked."""
    lower = [k for k in range(n // 2 + 1) if sps.binomtest(k, n, 0.5).pvalue <= alpha]
    return sorted({*lower, *(n - k for k in lower)})


def test_binomial_power_agrees_with_scipys_test_outcome_by_outcome():
    for n in [*range(1, 60), 97, 150]:
        rejecting = _rejected_by_scipy(n)
        for p in (0.55, 0.65, 0.8):
            expected = float(sps.binom.pmf(rejecting, n, p).sum()) if rejecting else 0.0
            assert power.binomial_power(n, p) == pytest.approx(expected, abs=1e-12)
    strict = float(sps.binom.pmf(_rejected_by_scipy(40, 0.01), 40, 0.65).sum())
    assert power.binomial_power(40, 0.65, alpha=0.01) == pytest.approx(strict, abs=1e-12)


def _needed_by_direct_scan(split: float, target: float = 0.8, up_to: int = 400) -> int:
    """One more than the last n <= up_to whose power is below the target: the documented rule,
    by brute force over the null's probabilities (sum of the outcomes at most as likely)."""
    last_below = 0
    for n in range(1, up_to + 1):
        k = np.arange(n + 1)
        null = sps.binom.pmf(k, n, 0.5)
        p_values = np.array([null[null <= v * (1 + 1e-7)].sum() for v in null])
        if sps.binom.pmf(k[p_values <= 0.05], n, split).sum() < target:
            last_below = n
    return last_below + 1


@pytest.mark.parametrize("split", [0.65, 0.7, 0.75])
def test_preference_votes_needed_is_the_documented_rule(split):
    # 0.65: 93 before, where the power of 96 votes is 0.799 (the audit's case).
    assert power.preference_votes_needed(split)["decisive_votes"] == _needed_by_direct_scan(split)


def test_power_functions_refuse_what_they_cannot_reach_and_bad_arguments():
    import time

    start = time.perf_counter()
    for bad in [{"alpha": 0}, {"alpha": float("nan")}, {"power": 1}, {"power": 0.01}]:
        with pytest.raises(ValueError, match=r"alpha|power"):
            power.preference_votes_needed(0.6, **bad)
    with pytest.raises(ValueError, match=r"too close to 0\.5"):
        power.preference_votes_needed(0.50000001)
    with pytest.raises(ValueError, match=r"split='x' is not a number"):
        power.preference_votes_needed("x")
    with pytest.raises(ValueError, match=r"needs more than 100,000"):
        power.recognition_ratings_needed(0.5, 0.001)
    with pytest.raises(ValueError, match="alpha"):
        power.recognition_ratings_needed(0.7, 0.05, alpha=0)
    with pytest.raises(ValueError, match="alpha"):
        power.realism_raters_needed(0.3, 1.0, alpha=0)
    # Bounded: all of the above at once, where one search alone once ran past 90 s.
    assert time.perf_counter() - start < 30


def test_realism_raters_needed_matches_the_textbook_value():
    # d = 0.5 at alpha .05, power .8: 64 per group (Cohen 1988, Table 2.4.1).
    assert power.realism_raters_needed(0.5, 1.0)["ratings_per_system"] == 64


@pytest.mark.parametrize(("rate", "half_width"), [(0.7, 0.05), (0.5, 0.03), (0.95, 0.02), (0.2, 0.011), (0.99, 0.1)])
def test_recognition_ratings_needed_is_the_fewest_by_direct_scan(rate, half_width):
    # Directly: the first n whose Wilson interval (statsmodels) is no wider than that.
    from statsmodels.stats.proportion import proportion_confint

    n = 1
    while True:
        low, high = proportion_confint(rate * n, n, method="wilson")
        if (high - low) / 2 <= half_width + 1e-12:
            break
        n += 1
    assert power.recognition_ratings_needed(rate, half_width)["ratings"] == n


def test_recognition_ratings_needed_gives_that_width():
    n = power.recognition_ratings_needed(0.7, 0.05)["ratings"]
    from evalsite.stats.inference import proportion_ci

    low, high = proportion_ci(0.7 * n, n)
    assert (high - low) / 2 <= 0.0501
    low, high = proportion_ci(0.7 * (n * 0.9), n * 0.9)
    assert (high - low) / 2 > 0.05


def test_dry_run_recovers_the_stated_behaviour(clip_library, media_root):
    bare_stimuli(systems=["base", "full"], sentences=["a", "b", "c"], emotions=["happy", "sad"])
    study = create_study(
        kind="preference",
        systems=["base", "full"],
        sentences=["a", "b", "c"],
        emotions=["happy", "sad"],
        ratings_per_item=30,
        items_per_participant=6,
    )
    copy = design.study_copy_for_dry_run(study)
    assert copy.slug == f"{study.slug}-dry-run-1" and copy.items.count() == study.items.count()
    outcome = design.simulate_raters(copy, {"strengths": {"full": 1.0, "base": 0.0}, "ties": 0.3}, 40)
    assert outcome["completed"] == 30 and outcome["refused"] == 10  # 6 items x 30 ratings / 6 per rater
    pair = results_build(copy)["preference"]["pairs"][0]
    # Davidson's model with log-strengths 0 and 1, nu 0.3: P(full) = e / (1 + e + 0.3 sqrt(e)).
    e = np.e
    expected = e / (1 + e + 0.3 * np.sqrt(e))
    assert pair["counts"]["second"] / pair["n"] == pytest.approx(expected, abs=0.07)
    assert pair["n"] == 180 and study.sessions.count() == 0


def test_design_page(client, django_user_model):
    bare_stimuli(systems=["full"], sentences=["a"], emotions=["sad", "happy"])
    study = create_study(
        kind="emotion",
        systems=["full"],
        sentences=["a"],
        emotions=["sad", "happy"],
        ratings_per_item=5,
        items_per_participant=2,
    )
    assert client.get(f"/studies/{study.slug}/design/").status_code == 302
    client.force_login(django_user_model.objects.create_user("s", password="pw-long-enough-1", is_staff=True))
    page = client.get(f"/studies/{study.slug}/design/?rate=0.7&half_width=0.05&alpha=0.05").content.decode()
    assert "ratings" in page and "Wilson" in page
    bad = client.get(f"/studies/{study.slug}/design/?rate=2&half_width=0.05&alpha=0.05").content.decode()
    assert "rate=2.0 must be between 0 and 1 (exclusive)" in bad
    for query, message in [
        ("rate=0.7&half_width=0.05&alpha=0", "alpha=0.0 must be between 0 and 0.5"),
        ("rate=abc&half_width=0.05&alpha=0.05", "rate=&#x27;abc&#x27; is not a number"),
        ("rate=nan&half_width=0.05&alpha=0.05", "rate=&#x27;nan&#x27; must be a finite number"),
        ("rate=0.5&half_width=0.0001&alpha=0.05", "needs more than 100,000 ratings"),
    ]:
        answer = client.get(f"/studies/{study.slug}/design/?{query}")
        assert answer.status_code == 400 and message in answer.content.decode(), query
    answer = client.post(f"/studies/{study.slug}/design/", {"raters": "5", "behaviour": '{"recognition": 1.0}'})
    assert answer.status_code == 302 and answer["Location"] == f"/studies/{study.slug}-dry-run-1/results/"
    copy = Study.objects.get(slug=f"{study.slug}-dry-run-1")
    assert results_build(copy)["emotion"]["conditions"]["av"]["recognition"]["rate"] == 1.0
    refused = client.post(f"/studies/{study.slug}/design/", {"raters": "5", "behaviour": "{oops"})
    assert refused.status_code == 400 and "Dry run not started" in refused.content.decode()


def test_simulated_realism_answers_follow_the_stated_means():
    # The behaviour demo_crowd gives its participants: a rounded, clipped normal around each mean.
    from types import SimpleNamespace

    rng = np.random.default_rng(0)
    item = SimpleNamespace(expected=[], first=SimpleNamespace(system=SimpleNamespace(slug="original")))
    behaviour = {"means": {"original": 4.4}, "sd": 0.9}
    answers = [
        int(kind_of("realism").simulate(behaviour, item, swapped=False, careless=False, rng=rng)) for _ in range(4000)
    ]
    clipped = np.clip(np.round(np.random.default_rng(1).normal(4.4, 0.9, 400_000)), 1, 5).mean()
    assert np.mean(answers) == pytest.approx(clipped, abs=0.05) and set(answers) <= {1, 2, 3, 4, 5}
