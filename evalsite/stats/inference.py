"""The statistics of the paper's tables, each a small function over counts or arrays.

scipy and statsmodels do the standard parts (binomial test, Holm, Wilson and Clopper-Pearson
intervals, t intervals, Cohen's kappa); Fleiss' kappa for unequal numbers of raters per item and
the Bradley-Terry model with ties (Davidson 1970) are written out here.
"""

from __future__ import annotations

import numpy as np
from scipy import optimize, stats
from statsmodels.stats.multitest import multipletests
from statsmodels.stats.proportion import proportion_confint

CI_METHODS = {"wilson": "wilson", "clopper-pearson": "beta"}


def binomial_p(first: int, second: int) -> float | None:
    """Two-sided exact binomial test of first against second (ties left out); None without data."""
    n = int(first) + int(second)
    if n == 0:
        return None
    return float(stats.binomtest(int(first), n, 0.5, alternative="two-sided").pvalue)


def holm(p_values: list[float | None]) -> list[float | None]:
    """Holm-adjusted p-values; entries that are None stay None and are not counted."""
    present = [i for i, p in enumerate(p_values) if p is not None]
    out: list[float | None] = [None] * len(p_values)
    if present:
        adjusted = multipletests([p_values[i] for i in present], method="holm")[1]
        for i, p in zip(present, adjusted, strict=True):
            out[i] = float(p)
    return out


def proportion_ci(count, total, *, method: str = "wilson", alpha: float = 0.05) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the (1 - alpha) interval for count / total, elementwise.

    Cells with total 0 get NaN bounds.
    """
    count, total = np.asarray(count, float), np.asarray(total, float)
    if method not in CI_METHODS:
        raise ValueError(f"{method=} must be one of {', '.join(CI_METHODS)}")
    safe = np.where(total > 0, total, 1)
    low, high = proportion_confint(count, safe, alpha=alpha, method=CI_METHODS[method])
    low, high = np.asarray(low, float), np.asarray(high, float)
    return np.where(total > 0, low, np.nan), np.where(total > 0, high, np.nan)


def mean_ci(values: np.ndarray, alpha: float = 0.05) -> dict:
    """Mean, its t interval, n and standard deviation (ddof 1)."""
    values = np.asarray(values, float)
    n = len(values)
    if n == 0:
        return {"mean": None, "ci": [None, None], "n": 0, "sd": None}
    mean = float(values.mean())
    if n < 2:
        return {"mean": mean, "ci": [None, None], "n": 1, "sd": None}
    sd = float(values.std(ddof=1))
    half = float(stats.t.ppf(1 - alpha / 2, n - 1)) * sd / np.sqrt(n)
    return {"mean": mean, "ci": [mean - half, mean + half], "n": n, "sd": sd}


def cohen_kappa(confusion: np.ndarray) -> float | None:
    """Cohen's kappa of a square table (truth by answer): agreement beyond chance."""
    table = np.asarray(confusion, float)
    total = table.sum()
    if total == 0:
        return None
    observed = np.trace(table) / total
    expected = float((table.sum(axis=1) * table.sum(axis=0)).sum()) / total**2
    return None if expected == 1 else float((observed - expected) / (1 - expected))


def fleiss_kappa(counts: np.ndarray) -> float | None:
    """Fleiss' kappa from an (items, categories) table of how many raters chose each category.

    Items may have different numbers of raters (at least two each; others are ignored): each
    item's agreement is averaged as in Fleiss (1971), the category shares are pooled over all
    ratings. With equal numbers of raters this is Fleiss' formula exactly.
    """
    table = np.asarray(counts, float)
    n = table.sum(axis=1)
    table, n = table[n >= 2], n[n >= 2]
    if len(table) == 0:
        return None
    agreement = ((table * (table - 1)).sum(axis=1) / (n * (n - 1))).mean()
    shares = table.sum(axis=0) / n.sum()
    chance = float((shares**2).sum())
    return None if chance == 1 else float((agreement - chance) / (1 - chance))


def _davidson_objective(x: np.ndarray, wins: np.ndarray, losses: np.ndarray, ties: np.ndarray, pairs) -> tuple:
    """Davidson's negative log-likelihood and its gradient in x = (theta_2..theta_k, log nu),
    theta_1 = 0; ``wins``, ``losses``, ``ties`` are per pair (i < j) of ``pairs``."""
    i, j = pairs
    k = len(x)
    theta = np.concatenate([[0.0], x[: k - 1]])
    log_nu = x[k - 1]
    ti, tj = theta[i], theta[j]
    middle = log_nu + (ti + tj) / 2
    # log(pi_i + pi_j + nu sqrt(pi_i pi_j)) in a stable form.
    log_denominator = np.logaddexp(np.logaddexp(ti, tj), middle)
    ll = wins * (ti - log_denominator) + losses * (tj - log_denominator) + ties * (middle - log_denominator)
    n = wins + losses + ties
    tie_share = np.exp(middle - log_denominator)
    d_i = wins + ties / 2 - n * (np.exp(ti - log_denominator) + tie_share / 2)
    d_j = losses + ties / 2 - n * (np.exp(tj - log_denominator) + tie_share / 2)
    gradient_theta = np.bincount(i, d_i, minlength=k) + np.bincount(j, d_j, minlength=k)
    d_log_nu = (ties - n * tie_share).sum()
    return -ll.sum(), -np.concatenate([gradient_theta[1:k], [d_log_nu]])


def davidson_fit(wins: np.ndarray, ties: np.ndarray, *, start: np.ndarray | None = None) -> tuple[np.ndarray, float]:
    """Bradley-Terry strengths with ties (Davidson 1970) by maximum likelihood.

    Parameters
    ----------
    wins : ndarray of shape (k, k)
        ``wins[i, j]``: comparisons of i and j that i won.
    ties : ndarray of shape (k, k), symmetric
        ``ties[i, j]``: comparisons of i and j with no preference.
    start : ndarray of shape (k,), optional
        Log-strengths to start from (a bootstrap replicate starts from the point estimate).

    Returns
    -------
    log_strength : ndarray of shape (k,)
        Centred to mean zero; P(i beats j) = pi_i / (pi_i + pi_j + nu sqrt(pi_i pi_j)).
    nu : float
        The tie parameter.

    The estimate exists only when the systems' "beat or tied" graph is strongly connected
    (``davidson_ranking`` checks that first); the bounds only keep the optimiser finite.
    """
    wins, ties = np.asarray(wins, float), np.asarray(ties, float)
    k = len(wins)
    pairs = np.triu_indices(k, 1)
    x0 = np.zeros(k)
    if start is not None:
        x0[: k - 1] = np.asarray(start)[1:] - np.asarray(start)[0]
    args = (wins[pairs], wins.T[pairs], ties[pairs], pairs)
    bounds = [(-12, 12)] * (k - 1) + [(-12, 5)]
    result = optimize.minimize(_davidson_objective, x0, args=args, jac=True, method="L-BFGS-B", bounds=bounds)
    theta = np.concatenate([[0.0], result.x[: k - 1]])
    return theta - theta.mean(), float(np.exp(result.x[k - 1]))
