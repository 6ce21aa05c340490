"""The crossed random-intercept model against statsmodels' MixedLM (REML) on data it can fit."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest
import statsmodels.formula.api as smf
from numpy.testing import assert_allclose

from evalsite.stats.mixed import fit_crossed


def ratings(rng, n_raters=40, n_sentences=6, keep=0.6):
    means = np.array([3.0, 3.6, 4.2])
    u_r, u_s = rng.normal(0, 0.5, n_raters), rng.normal(0, 0.3, n_sentences)
    rows = [
        (r, s, k, means[k] + u_r[r] + u_s[s] + rng.normal(0, 0.7))
        for r in range(n_raters)
        for s in range(n_sentences)
        for k in range(3)
        if rng.random() < keep
    ]
    return pd.DataFrame(rows, columns=["rater", "sentence", "system", "y"])


def statsmodels_fit(frame):
    frame = frame.assign(group=1)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return smf.mixedlm(
            "y ~ 0 + C(system)", frame, groups="group",
            vc_formula={"rater": "0 + C(rater)", "sentence": "0 + C(sentence)"}, re_formula="0",
        ).fit(reml=True)  # fmt: skip


@pytest.mark.parametrize("seed", [0, 1])
def test_matches_statsmodels(seed):
    frame = ratings(np.random.default_rng(seed))
    fit = fit_crossed(frame.y.to_numpy(), np.eye(3)[frame.system], frame.rater.to_numpy(), frame.sentence.to_numpy())
    reference = statsmodels_fit(frame)
    assert_allclose(fit.beta, reference.fe_params.to_numpy(), atol=1e-4)
    assert_allclose(np.sqrt(np.diag(fit.cov_beta)), reference.bse_fe.to_numpy(), rtol=2e-3)
    assert fit.sigma2 == pytest.approx(reference.scale, rel=1e-3)
    variances = dict(zip(reference.model.exog_vc.names, reference.vcomp, strict=True))
    assert fit.var_rater == pytest.approx(variances["rater"], rel=5e-3)
    assert fit.var_sentence == pytest.approx(variances["sentence"], rel=5e-3)


def test_no_rater_variance_is_estimated_as_none(rng):
    # Independent scores around each system's mean: the random-effect variances shrink to ~0.
    n = 600
    system = rng.integers(0, 2, n)
    y = np.array([2.0, 4.0])[system] + rng.normal(0, 1, n)
    fit = fit_crossed(y, np.eye(2)[system], rng.integers(0, 30, n), rng.integers(0, 5, n))
    assert fit.var_rater < 0.05 and fit.var_sentence < 0.05
    assert_allclose(fit.beta, [y[system == 0].mean(), y[system == 1].mean()], atol=0.02)


@pytest.mark.slow
def test_system_effect_intervals_cover_about_95_percent(rng):
    """Simulated realism studies with rater and sentence effects: the share of the Wald 95%
    intervals of a system's effect that contain its true mean."""
    true_means = np.array([3.0, 3.5])
    hits, n_studies = 0, 200
    for _ in range(n_studies):
        n_raters, n_sentences = 30, 6
        u_r, u_s = rng.normal(0, 0.5, n_raters), rng.normal(0, 0.3, n_sentences)
        rater = np.repeat(np.arange(n_raters), n_sentences * 2)
        sentence = np.tile(np.repeat(np.arange(n_sentences), 2), n_raters)
        system = np.tile([0, 1], n_raters * n_sentences)
        y = true_means[system] + u_r[rater] + u_s[sentence] + rng.normal(0, 0.7, len(system))
        fit = fit_crossed(y, np.eye(2)[system], rater, sentence)
        se = np.sqrt(fit.cov_beta[0, 0])
        hits += abs(fit.beta[0] - true_means[0]) <= 1.96 * se
    # Six sentences make the sentence variance uncertain, so a little under 95% is expected.
    assert 0.90 <= hits / n_studies <= 0.98, hits / n_studies
