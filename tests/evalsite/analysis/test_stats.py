"""Each statistic against a hand computation or an independent implementation, and CI coverage by
simulation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose
from scipy import stats as sps
from statsmodels.stats import inter_rater

from evalsite.stats import inference as stats
from evalsite.stats import ranking


def test_binomial_p_by_hand():
    # 9 of 10 for the first system: P = 2 * (C(10,9) + C(10,10)) / 2^10.
    assert stats.binomial_p(9, 1) == pytest.approx(2 * 11 / 1024)
    assert stats.binomial_p(5, 5) == pytest.approx(1.0)
    assert stats.binomial_p(0, 0) is None


def test_holm_by_hand():
    # Sorted 0.01, 0.03, 0.04 times 3, 2, 1 -> 0.03, 0.06, 0.04, made monotone -> 0.03, 0.06, 0.06.
    assert_allclose(stats.holm([0.01, 0.04, 0.03]), [0.03, 0.06, 0.06])
    assert stats.holm([None, 0.02]) == [None, pytest.approx(0.02)]


def test_wilson_interval_by_its_formula():
    count, n, z = 30, 100, sps.norm.ppf(0.975)
    p = count / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    low, high = stats.proportion_ci(count, n)
    assert_allclose([low, high], [centre - half, centre + half], rtol=1e-10)


def test_clopper_pearson_by_beta_quantiles():
    low, high = stats.proportion_ci(7, 20, method="clopper-pearson")
    assert_allclose([low, high], [sps.beta.ppf(0.025, 7, 14), sps.beta.ppf(0.975, 8, 13)], rtol=1e-9)
    # An empty row has no interval.
    low, high = stats.proportion_ci([0, 3], [0, 10])
    assert np.isnan(low[0]) and np.isnan(high[0]) and 0 < low[1] < 0.3 < high[1]


def test_mean_ci_matches_scipy():
    values = np.array([3, 4, 4, 5, 2, 3, 4, 5, 5, 1], float)
    result = stats.mean_ci(values)
    interval = sps.t.interval(0.95, len(values) - 1, loc=values.mean(), scale=sps.sem(values))
    assert_allclose(result["ci"], interval, rtol=1e-12)
    assert result["n"] == 10 and result["sd"] == pytest.approx(values.std(ddof=1))


def test_cohen_kappa_by_hand_and_against_statsmodels():
    table = np.array([[20, 5], [10, 15]])
    # po = 35/50, pe = (25*30 + 25*20)/50^2 = 0.5 -> kappa = 0.4
    assert stats.cohen_kappa(table) == pytest.approx(0.4)
    rng = np.random.default_rng(3)
    big = rng.integers(0, 30, (6, 6)) + np.diag(rng.integers(20, 80, 6))
    assert stats.cohen_kappa(big) == pytest.approx(inter_rater.cohens_kappa(big).kappa)


def test_fleiss_kappa_against_statsmodels_and_fleiss_1971():
    # The worked example of Fleiss (1971) as tabulated on Wikipedia: 10 subjects, 14 raters, kappa 0.210.
    example = np.array(
        [[0, 0, 0, 0, 14], [0, 2, 6, 4, 2], [0, 0, 3, 5, 6], [0, 3, 9, 2, 0], [2, 2, 8, 1, 1],
         [7, 7, 0, 0, 0], [3, 2, 6, 3, 0], [2, 5, 3, 2, 2], [6, 5, 2, 1, 0], [0, 2, 2, 3, 7]]
    )  # fmt: skip
    assert stats.fleiss_kappa(example) == pytest.approx(0.210, abs=5e-4)
    rng = np.random.default_rng(4)
    table = rng.multinomial(20, [0.5, 0.2, 0.1, 0.1, 0.05, 0.05], size=40)
    assert stats.fleiss_kappa(table) == pytest.approx(inter_rater.fleiss_kappa(table))


def test_davidson_two_systems_has_the_closed_form():
    # Two systems: the model is saturated, so pi1/pi2 = wins/losses and nu = ties / sqrt(wins losses).
    wins = np.array([[0, 60], [30, 0]])
    ties = np.array([[0, 10], [10, 0]])
    theta, nu = stats.davidson_fit(wins, ties)
    assert theta[0] - theta[1] == pytest.approx(math.log(2), abs=1e-4)
    assert nu == pytest.approx(10 / math.sqrt(60 * 30), rel=1e-3)


def test_davidson_recovers_planted_strengths(rng):
    truth = np.array([0.8, 0.2, -0.3, -0.7])
    nu = 0.6
    k = len(truth)
    wins, ties = np.zeros((k, k)), np.zeros((k, k))
    for i in range(k):
        for j in range(i + 1, k):
            pi, pj = np.exp(truth[i]), np.exp(truth[j])
            denominator = pi + pj + nu * np.sqrt(pi * pj)
            won, lost, tied = rng.multinomial(
                4000, [pi / denominator, pj / denominator, nu * np.sqrt(pi * pj) / denominator]
            )
            wins[i, j], wins[j, i], ties[i, j], ties[j, i] = won, lost, tied, tied
    theta, fitted_nu = stats.davidson_fit(wins, ties)
    assert_allclose(theta, truth - truth.mean(), atol=0.05)
    assert fitted_nu == pytest.approx(nu, rel=0.08)
    boot = ranking.davidson_bootstrap(wins, ties, n_boot=100, rng=rng)
    assert np.all(boot["ci_low"] < theta) and np.all(theta < boot["ci_high"])


def test_wilson_and_clopper_pearson_cover_about_95_percent(rng):
    """Simulated studies: the share of intervals that contain the true rate."""
    for p, n in [(0.77, 120), (0.17, 60), (0.5, 30)]:
        counts = rng.binomial(n, p, size=4000)
        for method, lowest in (("wilson", 0.93), ("clopper-pearson", 0.945)):
            low, high = stats.proportion_ci(counts, np.full(4000, n), method=method)
            coverage = np.mean((low <= p) & (p <= high))
            assert lowest <= coverage <= 0.985, (p, n, method, coverage)


def test_t_interval_covers_about_95_percent(rng):
    # Realism scores: a discrete 1..5 scale from a rounded, clipped normal; its true mean by a large draw.
    draw = lambda size: np.clip(np.round(rng.normal(3.4, 1.0, size)), 1, 5)  # noqa: E731
    expected, hits = draw(2_000_000).mean(), 0
    for _ in range(2000):
        low, high = stats.mean_ci(draw(40))["ci"]
        hits += low <= expected <= high
    assert 0.93 <= hits / 2000 <= 0.97
