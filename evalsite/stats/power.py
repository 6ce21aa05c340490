"""How many ratings a study needs: the exact binomial test's power for preference pairs, the t
test's for realism means, and the Wilson interval's width for recognition rates."""

from __future__ import annotations

import numpy as np
from scipy import stats
from statsmodels.stats.power import TTestIndPower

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
