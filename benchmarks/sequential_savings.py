"""How many ratings sequential stopping saves on the paper's three studies, and whether its error
rates hold when studies stop early (issue 23).

    .venv/bin/python benchmarks/sequential_savings.py [--replications 1000]

Simulates each study many times, with raters drawn from the paper's findings, two ways:
the fixed design (every item gets its ratings, then the fixed-sample test) and the sequential one
(the study looks after every rating and stops each question when its betting confidence sequence
decides it, or when the fixed design's ratings are used up). Reports ratings used, decisions and
errors, and prints the markdown table of docs/benchmarks.md.

- Preference, Table 1: 7 pairs, 600 votes each in the paper; shares of first / second / no
  preference from Table 1; fixed: exact binomial test, Holm over the pairs; sequential: each pair's
  CS of the decisive share at alpha/7, stopped once it excludes 0.5.
- Realism, Table 2's ordering: 5 systems with mean scores 2.6, 2.9, 3.3, 3.6, 4.4 (sd 0.9, the
  demo's paper-like raters), 400 ratings each; "decided": adjacent systems' intervals no longer
  overlap. Fixed: Holm-adjusted t tests of adjacent systems.
- Recognition, section 5.2.3: 4 conditions with rates 0.73, 0.77, 0.52, 0.68, 1,200 ratings each;
  "decided": the rate's CS excludes chance (1/6), and then the rate known within +-0.05.
"""

from __future__ import annotations

import argparse
import datetime as dt
import sys
import time
from pathlib import Path

import numpy as np
from scipy import stats

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from machine import describe  # noqa: E402

from evalsite.stats import sequential  # noqa: E402
from evalsite.stats.inference import binomial_p, holm  # noqa: E402
from tests.paper_numbers import RECOGNITION, TABLE_1  # noqa: E402

THRESHOLD = np.log(1 / 0.05)


def first_crossing(path: np.ndarray, alpha: float) -> int | None:
    """Index of the first entry at or above log(1/alpha), or None."""
    hits = np.flatnonzero(path >= np.log(1 / alpha))
    return int(hits[0]) if len(hits) else None


def preference(replications: int, rng, null: bool = False) -> dict:
    pairs = list(TABLE_1)
    alpha = 0.05 / len(pairs)
    used = fixed_decided = sequential_decided = fixed_wrong = sequential_wrong = 0
    for _ in range(replications):
        fixed_p = []
        for pair in pairs:
            first, second, none = np.array(TABLE_1[pair]) / sum(TABLE_1[pair])
            if null:
                first = second = (first + second) / 2
            votes = rng.choice(3, size=600, p=[first, second, none])  # 0 first, 1 second, 2 tie
            truth = 0 if first > second else 1 if second > first else None
            decisive = np.flatnonzero(votes != 2)
            x = (votes[decisive] == 0).astype(float)
            stop = first_crossing(sequential.log_capital_path(x, 0.5, alpha), alpha)
            if stop is None:
                used += 600
            else:
                used += int(decisive[stop]) + 1
                sequential_decided += 1
                winner = 0 if x[: stop + 1].mean() > 0.5 else 1
                sequential_wrong += winner != truth
            fixed_p.append((binomial_p(int((votes == 0).sum()), int((votes == 1).sum())), votes, truth))
        for (_, votes, truth), p_holm in zip(fixed_p, holm([p for p, _, _ in fixed_p]), strict=True):
            if p_holm is not None and p_holm <= 0.05:
                fixed_decided += 1
                winner = 0 if (votes == 0).sum() > (votes == 1).sum() else 1
                fixed_wrong += winner != truth
    total = replications * len(pairs)
    return {
        "fixed": 600 * len(pairs),
        "used": used / replications,
        "fixed_decided": fixed_decided / replications,
        "sequential_decided": sequential_decided / replications,
        "fixed_wrong": fixed_wrong / total,
        "sequential_wrong": sequential_wrong / total,
    }


def realism(replications: int, rng, per_system: int = 400, look_every: int = 20) -> dict:
    means = np.array([2.6, 2.9, 3.3, 3.6, 4.4])
    used = fixed_decided = sequential_decided = wrong = 0
    for _ in range(replications):
        scores = np.clip(np.round(rng.normal(means[:, None], 0.9, (len(means), per_system))), 1, 5)
        stopped = per_system
        for n in range(look_every, per_system + 1, look_every):
            intervals = [sequential.scaled_mean_cs(scores[s, :n], 1, 5, 0.05 / len(means)) for s in range(len(means))]
            if all(intervals[s][1] < intervals[s + 1][0] for s in range(len(means) - 1)):
                stopped = n
                sequential_decided += 1
                break
        used += stopped * len(means)
        if stopped < per_system:
            wrong += not np.all(np.diff(scores[:, :stopped].mean(axis=1)) > 0)
        p_values = [stats.ttest_ind(scores[s], scores[s + 1]).pvalue for s in range(len(means) - 1)]
        fixed_decided += all(p <= 0.05 for p in holm(p_values))
    return {
        "fixed": per_system * len(means),
        "used": used / replications,
        "fixed_decided": fixed_decided / replications,
        "sequential_decided": sequential_decided / replications,
        "sequential_wrong": wrong / replications,
    }


def recognition(replications: int, rng, per_condition: int = 1200, look_every: int = 50) -> dict:
    rates = np.array(list(RECOGNITION.values()))
    alpha = 0.05 / len(rates)
    chance = 1 / 6
    used_decided = used_precise = covered = looks = 0
    for _ in range(replications):
        for rate in rates:
            x = (rng.random(per_condition) < rate).astype(float)
            stop = first_crossing(sequential.log_capital_path(x, chance, alpha), alpha)
            used_decided += per_condition if stop is None else stop + 1
            # Precision: the first look at which the CS is +-0.05 or narrower; coverage there.
            for n in range(look_every, per_condition + 1, look_every):
                low, high = sequential.proportion_cs(x[:n], alpha)
                if (high - low) / 2 <= 0.05 or n == per_condition:
                    used_precise += n
                    covered += low <= rate <= high
                    looks += 1
                    break
    total = replications * len(rates)
    return {
        "fixed": per_condition * len(rates),
        "used_decided": used_decided / replications,
        "used_precise": used_precise / replications,
        "coverage_at_stop": covered / looks,
        "conditions": total,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replications", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=2013)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    start = time.perf_counter()
    p = preference(args.replications, rng)
    null = preference(args.replications, rng, null=True)
    r = realism(max(args.replications // 5, 50), rng)
    e = recognition(max(args.replications // 5, 50), rng)
    print(f"date: {dt.date.today()}  machine: {describe()}  ({time.perf_counter() - start:.0f} s)")
    print(f"replications: preference {args.replications}, realism and recognition {max(args.replications // 5, 50)}")
    print()
    print("| study | fixed design: ratings | sequential: ratings used (saved) | decided: fixed / sequential | errors |")
    print("|---|---|---|---|---|")
    print(
        f"| preference, Table 1 (7 pairs x 600) | {p['fixed']:,} | {p['used']:,.0f} ({1 - p['used'] / p['fixed']:.0%}) | "
        f"{p['fixed_decided']:.2f} / {p['sequential_decided']:.2f} pairs of 7 | wrong-direction decisions per pair: "
        f"fixed {p['fixed_wrong']:.4f}, sequential {p['sequential_wrong']:.4f} |"
    )
    print(
        f"| preference, no differences (the null) | {null['fixed']:,} | {null['used']:,.0f} | "
        f"{null['fixed_decided']:.3f} / {null['sequential_decided']:.3f} pairs of 7 | false decisions per study: "
        f"fixed {null['fixed_decided']:.3f}, sequential {null['sequential_decided']:.3f} (alpha 0.05) |"
    )
    print(
        f"| realism, ordering of 5 systems (5 x 400) | {r['fixed']:,} | {r['used']:,.0f} ({1 - r['used'] / r['fixed']:.0%}) | "
        f"{r['fixed_decided']:.2f} / {r['sequential_decided']:.2f} of studies fully ordered | "
        f"wrong orderings when stopped: {r['sequential_wrong']:.3f} |"
    )
    print(
        f"| recognition, 4 conditions x 1,200: above chance | {e['fixed']:,} | {e['used_decided']:,.0f} "
        f"({1 - e['used_decided'] / e['fixed']:.0%}) | every condition | — |"
    )
    print(
        f"| recognition: rate within +-0.05 | {e['fixed']:,} | {e['used_precise']:,.0f} "
        f"({1 - e['used_precise'] / e['fixed']:.0%}) | — | coverage at the stopping time: {e['coverage_at_stop']:.3f} |"
    )


if __name__ == "__main__":
    main()
