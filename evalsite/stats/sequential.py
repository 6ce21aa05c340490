"""Anytime-valid confidence sequences for bounded means: intervals that may be looked at after
every rating, and a study stopped whenever they say so, without losing their coverage.

The betting confidence sequence of Waudby-Smith and Ramdas (2023, "Estimating means of bounded
random variables by betting", JRSS-B; their hedged capital process with the predictable plug-in
bet, their eq. 26-27 and Theorem 3): for observations X_1, X_2, ... in [0, 1] with mean m, a
gambler betting on X_i > m (and one on X_i < m) grows capital

    K_t^+(m) = prod_i (1 + lambda_i^+(m) (X_i - m)),   K_t^-(m) = prod_i (1 - lambda_i^-(m) (X_i - m)),

a nonnegative martingale at the true mean; by Ville's inequality the hedged capital
max(K^+ / 2, K^- / 2) exceeds 1 / alpha at ANY time with probability at most alpha. So

    C_t = {m : max(K_t^+(m), K_t^-(m)) / 2 < 1 / alpha}

covers the mean at every t at once, in particular at a time chosen by looking at the data. The
bets lambda_i depend on X_1..X_{i-1} only (a running mean and variance), truncated at 1/2 of what
keeps the capital positive.
"""

from __future__ import annotations

import numpy as np

TRUNCATION = 0.5
COARSE_GRID = 65
BISECTIONS = 30


def predictable_bets(x: np.ndarray, alpha: float) -> np.ndarray:
    """lambda_t from X_1..X_{t-1}: sqrt(2 log(2/alpha) / (sigma^2_{t-1} t log(1 + t))), with the
    running mean and variance started at 1/2 and 1/4 (the paper's predictable plug-in)."""
    t = np.arange(1, len(x) + 1, dtype=float)
    mean = (0.5 + np.cumsum(x)) / (t + 1)
    mean_before = np.concatenate([[0.5], mean[:-1]])
    variance = (0.25 + np.cumsum((x - mean_before) ** 2)) / (t + 1)
    variance_before = np.concatenate([[0.25], variance[:-1]])
    return np.sqrt(2 * np.log(2 / alpha) / (variance_before * t * np.log1p(t)))


# Bets below this never reach the truncation (1/2 of 1/m or of 1/(1-m) is at least 1/2), and
# log(1 + y) for |y| <= SMALL_BET is its Taylor series to y^4 within SMALL_BET^5 / 5 per term.
SMALL_BET = 0.05
ORDER = 4


class _Capital:
    """log of the hedged capital max(K^+, K^-) / 2 after all of ``x``, for any candidate mean.

    The large early bets are summed term by term; the long tail of small ones through power sums
    of (bet^k x^j), so that each candidate mean costs O(number of large bets), not O(n): a million
    ratings take milliseconds, not seconds."""

    def __init__(self, x: np.ndarray, bets: np.ndarray):
        small = bets < SMALL_BET
        self.x, self.bets = x[~small], bets[~small]
        tail_x, tail_bets = x[small], bets[small]
        # sums[k, j] = sum(bet^k x^j) over the tail, k = 1..ORDER, j = 0..k
        self.sums = np.zeros((ORDER + 1, ORDER + 1))
        bet_power = np.ones_like(tail_bets)
        for k in range(1, ORDER + 1):
            bet_power = bet_power * tail_bets
            x_power = np.ones_like(tail_x)
            for j in range(k + 1):
                self.sums[k, j] = float((bet_power * x_power).sum())
                x_power = x_power * tail_x

    def _tail(self, m: np.ndarray, sign: float) -> np.ndarray:
        """sum over the tail of log(1 + sign bet (x - m)) by its series."""
        from math import comb

        total = np.zeros_like(m)
        for k in range(1, ORDER + 1):
            # sum (bet (x - m))^k = sum_j C(k, j) (-m)^(k - j) sum(bet^k x^j)
            moment = sum(comb(k, j) * (-m) ** (k - j) * self.sums[k, j] for j in range(k + 1))
            total += (-1) ** (k + 1) * sign**k * moment / k
        return total

    def __call__(self, m) -> np.ndarray:
        m = np.atleast_1d(np.asarray(m, float))
        out = np.empty(len(m))
        for start in range(0, len(m), 16):  # bounded memory: (large bets, 16) at a time
            mm = m[start : start + 16]
            up = np.minimum(self.bets[:, None], TRUNCATION / np.maximum(mm, 1e-12)[None, :])
            down = np.minimum(self.bets[:, None], TRUNCATION / np.maximum(1 - mm, 1e-12)[None, :])
            deviation = self.x[:, None] - mm[None, :]
            log_up = np.log1p(up * deviation).sum(axis=0) + self._tail(mm, 1.0)
            log_down = np.log1p(-down * deviation).sum(axis=0) + self._tail(mm, -1.0)
            out[start : start + 16] = np.maximum(log_up, log_down) - np.log(2)
        return out


def log_capital_path(x, m: float, alpha: float = 0.05) -> np.ndarray:
    """log of the hedged capital for one candidate mean ``m`` after each of ``x``'s observations:
    the interval after t observations holds ``m`` exactly when entry t - 1 is below log(1/alpha).
    O(n) for all times at once, for simulations that look at a study after every rating."""
    x = np.asarray(x, float)
    bets = predictable_bets(x, alpha)
    up = np.minimum(bets, TRUNCATION / max(m, 1e-12))
    down = np.minimum(bets, TRUNCATION / max(1 - m, 1e-12))
    return np.maximum(np.cumsum(np.log1p(up * (x - m))), np.cumsum(np.log1p(-down * (x - m)))) - np.log(2)


def betting_cs(x, alpha: float = 0.05) -> tuple[float, float]:
    """The betting confidence sequence's interval after all of ``x`` (values in [0, 1], in the
    order they were observed): (low, high). (0, 1) without observations.

    The set is found on a grid of candidate means and its two ends refined by bisection.
    """
    x = np.asarray(x, float)
    if len(x) == 0:
        return 0.0, 1.0
    if x.min() < 0 or x.max() > 1:
        raise ValueError("observations must lie in [0, 1]")
    capital = _Capital(x, predictable_bets(x, alpha))
    threshold = np.log(1 / alpha)
    grid = np.linspace(0, 1, COARSE_GRID)
    inside = capital(grid) < threshold
    if not inside.any():
        # Finer than the grid: look around the mean.
        centre = float(np.clip(x.mean(), 0, 1))
        grid = np.clip(centre + np.linspace(-1, 1, COARSE_GRID) / COARSE_GRID, 0, 1)
        inside = capital(grid) < threshold
        if not inside.any():
            return centre, centre
    first, last = np.flatnonzero(inside)[[0, -1]]

    def edge(outside: float, within: float) -> float:
        for _ in range(BISECTIONS):
            middle = (outside + within) / 2
            if capital(middle)[0] < threshold:
                within = middle
            else:
                outside = middle
        return within

    low = grid[first] if first == 0 else edge(grid[first - 1], grid[first])
    high = grid[last] if last == len(grid) - 1 else edge(grid[last + 1], grid[last])
    return float(low), float(high)


def proportion_cs(successes_in_order, alpha: float = 0.05) -> tuple[float, float]:
    """The confidence sequence of a proportion from 0/1 outcomes in the order observed."""
    return betting_cs(np.asarray(successes_in_order, float), alpha)


def scaled_mean_cs(values_in_order, low: float, high: float, alpha: float = 0.05) -> tuple[float, float]:
    """The confidence sequence of the mean of values bounded in [low, high] (e.g. a 1-5 scale)."""
    values = (np.asarray(values_in_order, float) - low) / (high - low)
    a, b = betting_cs(values, alpha)
    return low + a * (high - low), low + b * (high - low)
