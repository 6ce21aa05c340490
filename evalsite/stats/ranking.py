"""A ranking of systems from pairwise votes that says what it cannot estimate.

Davidson's Bradley-Terry model with ties has a finite maximum-likelihood estimate only where the
systems' "beat or tied" graph is strongly connected: a system that was never chosen (no win, no
tie) has a strength that the likelihood drives to minus infinity, one never beaten to plus
infinity, and systems never compared with each other, directly or through others, have no common
scale. So, before fitting:

- the comparison graph is split into its connected parts, each ranked on its own scale;
- in each part, systems never chosen (or never beaten) against the rest are set aside, again and
  again, and reported as unbounded below (above), with a one-sided 95% likelihood-ratio bound
  against the strengths of the rest (conditional on them);
- what remains is fitted and bootstrapped, if it is strongly connected; otherwise the part has no
  ranking, and a note says why.
"""

from __future__ import annotations

import numpy as np
from scipy import optimize, stats

from evalsite.stats.inference import davidson_fit


def _components(adjacency: np.ndarray) -> list[np.ndarray]:
    """Connected parts of an undirected graph (boolean adjacency), each as sorted indices."""
    k = len(adjacency)
    seen = np.zeros(k, bool)
    parts = []
    for start in range(k):
        if seen[start]:
            continue
        stack, members = [start], []
        seen[start] = True
        while stack:
            v = stack.pop()
            members.append(v)
            for w in np.flatnonzero(adjacency[v] & ~seen):
                seen[w] = True
                stack.append(int(w))
        parts.append(np.array(sorted(members)))
    return parts


def _strongly_connected(directed: np.ndarray) -> bool:
    """Whether every node reaches every other along the directed edges."""
    k = len(directed)
    if k <= 1:
        return True
    for graph in (directed, directed.T):
        reached = np.zeros(k, bool)
        reached[0] = True
        stack = [0]
        while stack:
            v = stack.pop()
            for w in np.flatnonzero(graph[v] & ~reached):
                reached[w] = True
                stack.append(int(w))
        if not reached.all():
            return False
    return True


def one_sided_bound(theta_others: np.ndarray, nu: float, n_lost: np.ndarray, *, above: bool, alpha: float = 0.05):
    """The one-sided (1 - alpha) likelihood-ratio bound on the log-strength of a system that lost
    (``above=False``) or won (``above=True``) all of its ``n_lost[j]`` comparisons with systems of
    log-strength ``theta_others[j]``, those held at their estimates.

    The log-likelihood of such a system rises monotonically towards 0 as its strength goes to minus
    (plus) infinity; the bound is where it has fallen by chi2_1(1 - 2 alpha) / 2 below that supremum.
    """
    drop = stats.chi2.ppf(1 - 2 * alpha, 1) / 2
    log_nu = np.log(nu)
    sign = 1.0 if above else -1.0

    def shortfall(theta: float) -> float:
        # log P(the other beat this one) = theta_j - log D (or theta - log D when this one won).
        log_denominator = np.logaddexp(np.logaddexp(theta, theta_others), log_nu + (theta + theta_others) / 2)
        winner = theta if above else theta_others
        return float(-(n_lost * (winner - log_denominator)).sum()) - drop

    centre = float(np.mean(theta_others))
    far = centre + sign * 60.0
    near = centre - sign * 60.0
    if shortfall(far) > 0 or shortfall(near) < 0:
        return None
    return float(optimize.brentq(shortfall, min(near, far), max(near, far), xtol=1e-6))


def _set_aside(wins: np.ndarray, ties: np.ndarray, members: list[int]) -> tuple[list[int], dict[int, str]]:
    """Repeatedly remove systems never chosen / never beaten against the remaining ones."""
    active, unbounded = list(members), {}
    while len(active) >= 2:
        sub = np.ix_(active, active)
        chosen = (wins[sub] + ties[sub]).sum(axis=1)
        beaten = (wins[sub].T + ties[sub]).sum(axis=1)
        compared = (wins[sub] + wins[sub].T + ties[sub]).sum(axis=1) > 0
        below = [active[i] for i in np.flatnonzero((chosen == 0) & compared)]
        above = [active[i] for i in np.flatnonzero((beaten == 0) & compared)]
        if not below and not above:
            break
        for v in below:
            unbounded[v] = "below"
        for v in above:
            unbounded.setdefault(v, "above")
        active = [v for v in active if v not in unbounded]
    return active, unbounded


def davidson_ranking(
    wins: np.ndarray, ties: np.ndarray, *, n_boot: int = 200, rng: np.random.Generator, alpha: float = 0.05
) -> dict:
    """Log-strengths per connected part with bootstrap intervals, and what could not be estimated.

    Parameters
    ----------
    wins : ndarray of shape (k, k)
        ``wins[i, j]``: comparisons of i and j that i won.
    ties : ndarray of shape (k, k), symmetric
        Comparisons of i and j with no preference.
    n_boot : int
        Bootstrap replicates (0: no intervals).

    Returns
    -------
    dict
        ``rows``: one per system compared at all, ``{"index", "part", "log_strength", "ci",
        "unbounded"}`` (``log_strength`` None where it is not estimable, ``unbounded`` "below",
        "above" or None); ``tie_parameter`` per part (None where not fitted); ``notes``.
    """
    wins, ties = np.asarray(wins, float), np.asarray(ties, float)
    compared = (wins + wins.T + ties) > 0
    present = np.flatnonzero(compared.any(axis=1))
    rows, notes, tie_parameters = [], [], []
    if len(present) < 2:
        return {"rows": [], "tie_parameter": [], "notes": ["no comparisons yet: no ranking"]}
    parts = [present[p] for p in _components(compared[np.ix_(present, present)])]
    if len(parts) > 1:
        notes.append(
            f"the design falls into {len(parts)} parts never compared with each other: each is ranked on its own "
            "scale, and strengths of different parts cannot be compared"
        )
    for number, part in enumerate(parts):
        members = [int(v) for v in part]
        sub = np.ix_(members, members)
        if wins[sub].sum() == 0:
            notes.append(f"part {number + 1}: no decisive votes (all ties): no ranking")
            rows += [_row(v, number, None, [None, None], None) for v in members]
            tie_parameters.append(None)
            continue
        active, unbounded = _set_aside(wins, ties, members)
        finite = len(active) >= 2 and _strongly_connected((wins + ties)[np.ix_(active, active)] > 0)
        if len(active) >= 2 and not finite:
            notes.append(
                f"part {number + 1}: some systems beat others without ever losing to them (nor tying): "
                "their strengths differ without bound, so this part has no ranking"
            )
        if not finite:
            rows += [_row(v, number, None, [None, None], unbounded.get(v)) for v in members]
            tie_parameters.append(None)
            continue
        fit = davidson_bootstrap(wins[np.ix_(active, active)], ties[np.ix_(active, active)], n_boot=n_boot, rng=rng)
        tie_parameters.append(fit["nu"])
        for position, v in enumerate(active):
            rows.append(
                _row(
                    v, number, fit["log_strength"][position], [fit["ci_low"][position], fit["ci_high"][position]], None
                )
            )
        for v, side in unbounded.items():
            against = [position for position, w in enumerate(active) if wins[v, w] + wins[w, v] > 0]
            counts = np.array([wins[v, active[p]] if side == "above" else wins[active[p], v] for p in against])
            bound = (
                one_sided_bound(fit["log_strength"][against], fit["nu"], counts, above=side == "above", alpha=alpha)
                if against
                else None
            )
            rows.append(_row(v, number, None, [bound, None] if side == "above" else [None, bound], side))
            notes.append(
                f"part {number + 1}: a system was {'never beaten' if side == 'above' else 'never chosen'}: its "
                f"strength is unbounded {side}; its interval is a one-sided 95% likelihood-ratio bound against "
                "the others' estimates"
            )
    return {"rows": rows, "tie_parameter": tie_parameters, "notes": list(dict.fromkeys(notes))}


def _row(index, part, log_strength, ci, unbounded) -> dict:
    return {"index": int(index), "part": part, "log_strength": log_strength, "ci": ci, "unbounded": unbounded}


def davidson_bootstrap(
    wins: np.ndarray, ties: np.ndarray, *, n_boot: int = 200, rng: np.random.Generator, alpha: float = 0.05
) -> dict:
    """Strengths with percentile bootstrap intervals (None without replicates).

    Each replicate resamples the comparisons of every pair of systems with replacement (a
    multinomial draw over that pair's win / loss / tie counts), so the design's pairs keep their
    sizes; the cost follows the number of pairs, not of responses. Replicates start from the
    point estimate, and the analytic gradient makes each fit a few milliseconds.
    """
    wins, ties = np.asarray(wins, float), np.asarray(ties, float)
    k = len(wins)
    theta, nu = davidson_fit(wins, ties)
    if n_boot <= 0:
        none = np.full(k, None)
        return {"log_strength": theta, "ci_low": none, "ci_high": none, "nu": nu}
    upper = np.triu_indices(k, 1)
    observed = np.stack([wins[upper], wins.T[upper], ties[upper]], axis=1)  # (pairs, 3)
    totals = observed.sum(axis=1).astype(np.int64)
    shares = observed / np.where(totals > 0, totals, 1)[:, None]
    shares[totals == 0] = [1.0, 0.0, 0.0]  # no comparisons: draws of zero votes
    counts = rng.multinomial(totals, shares, size=(n_boot, len(totals)))  # (n_boot, pairs, 3)
    draws = np.empty((n_boot, k))
    for b in range(n_boot):
        w, t = np.zeros((k, k)), np.zeros((k, k))
        w[upper], w.T[upper], t[upper] = counts[b, :, 0], counts[b, :, 1], counts[b, :, 2]
        draws[b] = davidson_fit(w, t + t.T, start=theta)[0]
    low, high = np.quantile(draws, [alpha / 2, 1 - alpha / 2], axis=0)
    return {"log_strength": theta, "ci_low": low, "ci_high": high, "nu": nu}
