"""How many ratings a study needs: the exact binomial test's power for preference pairs, the t
test's for realism means, and the Wilson interval's width for recognition rates.

Every function checks its arguments (finite, in range) and refuses, with a message naming the
argument, a target it cannot reach within ``MAX_N`` ratings, instead of returning an unchecked n.
Each runs in O(n) or less: the binomial test's rejection region comes from the null's cdf, and
the power of every n up to the answer is computed at once.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import stats
from statsmodels.stats.power import TTestIndPower

from synthesis import EMOTIONS

MAX_N = 100_000


def _check_unit(name: str, value: float, *, low: float = 0.0, high: float = 1.0) -> float:
    """``value`` as a float strictly between ``low`` and ``high``, or a ValueError naming it."""
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}={value!r} is not a number") from None
    if not math.isfinite(value) or not low < value < high:
        raise ValueError(f"{name}={value!r} must be between {low:g} and {high:g} (exclusive)")
    return value


def _check_alpha_power(alpha: float, power: float | None = None) -> None:
    alpha = _check_unit("alpha", alpha, high=0.5)
    if power is not None and _check_unit("power", power) <= alpha:
        raise ValueError(f"power={power!r} must be above alpha={alpha!r}")


def critical_counts(n: np.ndarray, alpha: float = 0.05) -> np.ndarray:
    """For each number of decisive votes ``n``, the largest count ``c`` whose two-sided exact
    binomial test of 0.5 rejects: the test rejects exactly when the first system's count is at
    most ``c`` or at least ``n - c``; -1 where it never rejects.

    The null is symmetric, so the two-sided p-value of a count k below n/2 is 2 F(k) (F the null's
    cdf), growing with k: the region is a lower and an upper tail, cut where 2 F(c) <= alpha.
    """
    n = np.asarray(n, dtype=np.int64)
    c = stats.binom.ppf(alpha / 2, n, 0.5).astype(np.int64)  # smallest c with F(c) >= alpha / 2
    # ppf is found numerically: step to the exact boundary, a tail of at most alpha on each side.
    for _ in range(2):
        too_big = (c >= 0) & (2 * stats.binom.cdf(c, n, 0.5) > alpha)
        c = np.where(too_big, c - 1, c)
    room = 2 * stats.binom.cdf(c + 1, n, 0.5) <= alpha
    c = np.where(room, c + 1, c)
    return np.where(2 * c < n, c, -1)


def binomial_powers(n: np.ndarray, p: float, alpha: float = 0.05) -> np.ndarray:
    """Power of the two-sided exact binomial test of 0.5 for each ``n`` decisive votes, when the
    true share of votes for the first system is ``p``."""
    n = np.asarray(n, dtype=np.int64)
    c = critical_counts(n, alpha)
    power = stats.binom.cdf(c, n, p) + stats.binom.sf(n - c - 1, n, p)
    return np.where(c >= 0, power, 0.0)


def binomial_power(n: int, p: float, alpha: float = 0.05) -> float:
    """Power of the two-sided exact binomial test of 0.5 with ``n`` decisive votes when the true
    share of votes for the first system is ``p``."""
    return float(binomial_powers(np.array([n]), p, alpha)[0])


def preference_votes_needed(split: float, *, tie_share: float = 0.0, alpha: float = 0.05, power: float = 0.8) -> dict:
    """Votes per pair to detect a ``split`` (share of decisive votes for one system, e.g. 0.6) with
    the exact binomial test, when ``tie_share`` of all votes say "no preference".

    The exact test's power is not monotone in n (it zig-zags with the discreteness of the
    rejection region), so the answer is the smallest n from which the power stays at or above the
    target: one more than the last n below it. The power of every n is computed up to well past
    the point where it settles (the first n whose power exceeds the midpoint between the target
    and 1, and a quarter more), beyond which the zig-zag is far smaller than that margin.
    """
    split = _check_unit("split", split, low=0.5)
    if not 0 <= float(tie_share) < 1:
        raise ValueError(f"tie_share={tie_share!r} must be in [0, 1)")
    _check_alpha_power(alpha, power)
    # A split so close to 0.5 that even the (optimistic) normal approximation needs far more votes
    # is refused at once; the exact test never needs fewer.
    z_alpha, z_power = stats.norm.ppf(1 - alpha / 2), stats.norm.ppf(power)
    approximate = ((z_alpha * 0.5 + z_power * math.sqrt(split * (1 - split))) / (split - 0.5)) ** 2
    if approximate > 1.5 * MAX_N:
        raise ValueError(
            f"split={split!r} is too close to 0.5 to reach power {power:g} with at most {MAX_N:,} votes per pair"
        )
    # Powers of n = 1..limit, the limit growing fourfold until the power has settled within it.
    limit = 256
    while True:
        powers = binomial_powers(np.arange(1, limit + 1), split, alpha)
        settled = np.flatnonzero(powers >= (1 + power) / 2)
        if len(settled) and (settled[0] + 1) * 1.25 <= limit:
            break
        if limit >= MAX_N:
            raise ValueError(
                f"split={split!r} is too close to 0.5 to reach power {power:g} with at most {MAX_N:,} votes per pair"
            )
        limit = min(4 * limit, MAX_N)
    scanned = powers[: int((settled[0] + 1) * 1.25)]
    below = np.flatnonzero(scanned < power)
    needed = int(below[-1]) + 2 if len(below) else 1  # index i is n = i + 1
    return {
        "decisive_votes": needed,
        "total_votes": int(np.ceil(needed / (1 - tie_share))),
        "power": round(float(powers[needed - 1]), 4),
    }


def realism_raters_needed(difference: float, sd: float, *, alpha: float = 0.05, power: float = 0.8) -> dict:
    """Ratings per system to detect a difference in mean score (two-sided t test, equal groups)."""
    difference, sd = float(difference), float(sd)
    if not (math.isfinite(difference) and math.isfinite(sd)) or difference <= 0 or sd <= 0:
        raise ValueError(f"difference={difference!r} and sd={sd!r} must be positive numbers")
    _check_alpha_power(alpha, power)
    effect = difference / sd
    if effect < 1e-3:
        raise ValueError(f"difference={difference:g} is too small against sd={sd:g} to detect (effect size < 0.001)")
    n = TTestIndPower().solve_power(effect_size=effect, alpha=alpha, power=power, alternative="two-sided")
    if not np.isfinite(n) or n > MAX_N:
        raise ValueError(f"difference={difference:g} needs more than {MAX_N:,} ratings per system")
    return {"ratings_per_system": int(np.ceil(n)), "effect_size": round(effect, 4)}


def wilson_half_width(rate: float, n: np.ndarray, alpha: float = 0.05) -> np.ndarray:
    """Half-width of the Wilson interval of a proportion ``rate`` observed in ``n`` ratings."""
    z = stats.norm.ppf(1 - alpha / 2)
    n = np.asarray(n, dtype=float)
    return z * np.sqrt(rate * (1 - rate) / n + z * z / (4 * n * n)) / (1 + z * z / n)


def recognition_ratings_needed(rate: float, half_width: float, *, alpha: float = 0.05) -> dict:
    """The fewest ratings per condition for a Wilson interval no wider than +-``half_width`` at
    ``rate``. The half-width falls with n, so the answer is found by bisection."""
    rate = _check_unit("rate", rate)
    half_width = _check_unit("half_width", half_width, high=0.5)
    _check_alpha_power(alpha)
    if wilson_half_width(rate, MAX_N, alpha) > half_width:
        raise ValueError(f"half_width={half_width:g} needs more than {MAX_N:,} ratings at rate={rate:g}")
    low, high = 0, MAX_N  # half(low) > target (or low = 0), half(high) <= target
    while high - low > 1:
        middle = (low + high) // 2
        if wilson_half_width(rate, middle, alpha) <= half_width:
            high = middle
        else:
            low = middle
    return {"ratings": high, "chance": round(1 / len(EMOTIONS), 4)}
