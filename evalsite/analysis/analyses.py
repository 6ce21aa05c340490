"""The analysis of each study kind, declared as one class per kind (docs/results-format.md).

Each class turns a ``ResponseTable`` into the JSON-ready result of the paper's table or figure,
and flattens it into CSV rows. Everything is counting over arrays; the statistics are in ``stats``.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.stats import norm

from evalsite.analysis import stats
from evalsite.analysis.mixed import fit_crossed
from evalsite.analysis.table import ResponseTable
from synthesis import EMOTIONS


def _round(x, digits: int = 4):
    if x is None:
        return None
    if isinstance(x, np.ndarray) and x.ndim == 0:
        x = x.item()
    if isinstance(x, list | tuple | np.ndarray):
        return [_round(v, digits) for v in x]
    x = float(x)
    return None if np.isnan(x) else round(x, digits)


def _p(x):
    """A p-value to four significant digits (fixed decimals would print 3e-9 as 0.0)."""
    return None if x is None else float(f"{float(x):.4g}")


def _percent(counts: np.ndarray) -> list[float]:
    total = counts.sum()
    return [_round(100 * c / total, 2) if total else None for c in counts]


class PreferenceAnalysis:
    """Table 1: per pair of systems, first / second / no preference, with exact binomial tests."""

    kind = "preference"

    def pair_counts(self, table: ResponseTable) -> dict[tuple[str, str], np.ndarray]:
        """(first system, second system) -> response indices of that pair's items."""
        pairs = np.array(
            [f"{a}\0{b}" for a, b in zip(table.items.first_system, table.items.second_system, strict=True)]
        )
        out = {}
        for key in sorted(set(pairs)):
            members = np.flatnonzero(pairs == key)
            out[tuple(key.split("\0"))] = np.flatnonzero(np.isin(table.item, members))
        return out

    def counts(self, answers: np.ndarray) -> dict:
        first, second, none = np.bincount(answers, minlength=3)[:3]
        return {"first": int(first), "second": int(second), "none": int(none)}

    def analyse(self, table: ResponseTable, *, rng: np.random.Generator, n_boot: int = 200, **options) -> dict:
        emotions = np.array(table.items.emotion)
        pairs = []
        for (a, b), rows in self.pair_counts(table).items():
            answers = table.answer[rows]
            counts = self.counts(answers)
            by_emotion = {}
            for emotion in [e for e in EMOTIONS if e in set(emotions)]:
                mine = rows[emotions[table.item[rows]] == emotion]
                c = self.counts(table.answer[mine])
                by_emotion[emotion] = {
                    "counts": c,
                    "percent": dict(zip(c, _percent(np.array(list(c.values()))), strict=True)),
                    "p_value": _p(stats.binomial_p(c["first"], c["second"])),
                }
            pairs.append(
                {
                    "systems": [a, b],
                    "n": int(len(rows)),
                    "counts": counts,
                    "percent": dict(zip(counts, _percent(np.array(list(counts.values()))), strict=True)),
                    "p_value": stats.binomial_p(counts["first"], counts["second"]),
                    "by_emotion": by_emotion,
                    # Order effects: how often the left-hand video won, whatever the system.
                    "left_chosen": int(
                        ((answers == 0) & ~table.swapped[rows]).sum() + ((answers == 1) & table.swapped[rows]).sum()
                    ),
                }
            )
        for pair, p_holm in zip(pairs, stats.holm([p["p_value"] for p in pairs]), strict=True):
            pair["p_value"], pair["p_holm"] = _p(pair["p_value"]), _p(p_holm)
        return {"pairs": pairs, "ranking": self.ranking(pairs, rng=rng, n_boot=n_boot)}

    def ranking(self, pairs: list[dict], *, rng: np.random.Generator, n_boot: int) -> dict | None:
        """Bradley-Terry-Davidson strengths with bootstrap 95% intervals (three systems or more)."""
        systems = sorted({s for p in pairs for s in p["systems"]})
        if len(systems) < 3:
            return None
        index = {s: i for i, s in enumerate(systems)}
        wins, ties = np.zeros((len(systems),) * 2), np.zeros((len(systems),) * 2)
        for p in pairs:
            i, j = (index[s] for s in p["systems"])
            wins[i, j] += p["counts"]["first"]
            wins[j, i] += p["counts"]["second"]
            ties[i, j] += p["counts"]["none"]
            ties[j, i] += p["counts"]["none"]
        fit = stats.davidson_bootstrap(wins, ties, n_boot=n_boot, rng=rng)
        order = np.argsort(-fit["log_strength"])
        return {
            "model": "Bradley-Terry with ties (Davidson 1970); log-strengths centred on zero",
            "systems": [
                {
                    "system": systems[i],
                    "log_strength": _round(fit["log_strength"][i]),
                    "ci": [_round(fit["ci_low"][i]), _round(fit["ci_high"][i])],
                }
                for i in order
            ],
            "tie_parameter": _round(fit["nu"]),
            "bootstrap_replicates": n_boot,
        }

    def csv_rows(self, result: dict) -> list[dict]:
        rows = []
        for pair in result["pairs"]:
            scopes = [("all", pair), *pair["by_emotion"].items()]
            for scope, part in scopes:
                rows.append(
                    {
                        "first": pair["systems"][0],
                        "second": pair["systems"][1],
                        "emotion": scope,
                        **{f"n_{k}": v for k, v in part["counts"].items()},
                        **{f"percent_{k}": v for k, v in part["percent"].items()},
                        "p_value": part["p_value"],
                        "p_holm": pair["p_holm"] if scope == "all" else "",
                    }
                )
        return rows


class RealismAnalysis:
    """Table 2: per system the mean realism score with its t interval, and a mixed model."""

    kind = "realism"

    def analyse(self, table: ResponseTable, *, rng: np.random.Generator, **options) -> dict:
        scores = table.answer + 1  # answers "1".."5" are codes 0..4
        system = np.array(table.items.first_system)[table.item] if table.n else np.array([], str)
        systems = {}
        for name in sorted(set(system)):
            summary = stats.mean_ci(scores[system == name])
            systems[name] = {**{k: _round(v) for k, v in summary.items()}, "n": summary["n"]}
        return {"systems": systems, "mixed_model": self.mixed_model(table, scores, system)}

    def mixed_model(self, table: ResponseTable, scores, system) -> dict | None:
        """Score ~ system, with crossed random intercepts for rater and sentence (REML)."""
        names = sorted(set(system))
        if table.n < 10:
            return None
        _, rater = np.unique(table.session, return_inverse=True)
        _, sentence = np.unique(np.array(table.items.sentence)[table.item], return_inverse=True)
        design = (system[:, None] == np.array(names)[None, :]).astype(float)
        fit = fit_crossed(scores.astype(float), design, rater, sentence)
        se = np.sqrt(np.diag(fit.cov_beta))
        z = float(norm.ppf(0.975))
        effects = {
            name: {
                "estimate": _round(fit.beta[i]),
                "ci": [_round(fit.beta[i] - z * se[i]), _round(fit.beta[i] + z * se[i])],
            }
            for i, name in enumerate(names)
        }
        comparisons = []
        for i, j in itertools.combinations(range(len(names)), 2):
            difference = fit.beta[i] - fit.beta[j]
            variance = fit.cov_beta[i, i] + fit.cov_beta[j, j] - 2 * fit.cov_beta[i, j]
            p = float(2 * norm.sf(abs(difference) / np.sqrt(variance))) if variance > 0 else None
            comparisons.append({"systems": [names[i], names[j]], "difference": _round(difference), "p_value": p})
        for c, p_holm in zip(comparisons, stats.holm([c["p_value"] for c in comparisons]), strict=True):
            c["p_value"], c["p_holm"] = _p(c["p_value"]), _p(p_holm)
        return {
            "formula": "score ~ 0 + system, random intercepts: rater, sentence (crossed); REML",
            "system_effects": effects,
            "pairwise": comparisons,
            "variance": {
                "rater": _round(fit.var_rater),
                "sentence": _round(fit.var_sentence),
                "residual": _round(fit.sigma2),
            },
            "n_raters": int(rater.max()) + 1,
            "n_sentences": int(sentence.max()) + 1,
        }

    def csv_rows(self, result: dict) -> list[dict]:
        effects = (result.get("mixed_model") or {}).get("system_effects", {})
        return [
            {
                "system": name,
                "mean": s["mean"],
                "ci_low": s["ci"][0],
                "ci_high": s["ci"][1],
                "n": s["n"],
                "sd": s["sd"],
                "mixed_estimate": effects.get(name, {}).get("estimate", ""),
                "mixed_ci_low": (effects.get(name, {}).get("ci") or ["", ""])[0],
                "mixed_ci_high": (effects.get(name, {}).get("ci") or ["", ""])[1],
            }
            for name, s in result["systems"].items()
        ]


class EmotionAnalysis:
    """Fig. 5: per condition the confusion matrix with CIs, recognition rates and kappas."""

    kind = "emotion"

    def analyse(self, table: ResponseTable, *, ci_method: str = "wilson", **options) -> dict:
        labels = list(EMOTIONS)
        k = len(labels)
        truth = np.array([labels.index(e) if e in labels else -1 for e in table.items.emotion], int)
        conditions = {}
        condition_of = np.array(table.items.condition)
        system_of = np.array(table.items.first_system)
        systems = sorted(set(system_of))
        groups = [
            (sys, c)
            for sys in systems
            for c in ("av", "video", "audio")
            if ((system_of == sys) & (condition_of == c)).any()
        ]
        for system, condition in groups:
            # One system: the groups are the conditions; several (e.g. original footage beside the
            # synthesis, as in Fig. 5): "system/condition".
            key = condition if len(systems) == 1 else f"{system}/{condition}"
            in_group = (condition_of == condition) & (system_of == system)
            rows = np.flatnonzero(in_group[table.item])
            true = truth[table.item[rows]]
            answer = table.answer[rows]
            counts = np.bincount(true * k + answer, minlength=k * k).reshape(k, k)
            row_totals = counts.sum(axis=1, keepdims=True)
            low, high = stats.proportion_ci(counts, np.broadcast_to(row_totals, counts.shape), method=ci_method)
            correct = int(np.trace(counts))
            rec_low, rec_high = stats.proportion_ci(correct, counts.sum(), method=ci_method)
            diag = np.diag(counts)
            per_low, per_high = stats.proportion_ci(diag, row_totals[:, 0], method=ci_method)
            # Fleiss: per item, how many raters chose each emotion.
            item_rows = table.item[rows]
            members = np.unique(item_rows)
            remap = np.searchsorted(members, item_rows)
            per_item = np.bincount(remap * k + answer, minlength=len(members) * k).reshape(len(members), k)
            conditions[key] = {
                "system": system,
                "condition": condition,
                "labels": labels,
                "n": int(counts.sum()),
                "counts": counts.tolist(),
                "rates": _round(np.where(row_totals > 0, counts / np.maximum(row_totals, 1), np.nan), 4),
                "ci_low": _round(low, 4),
                "ci_high": _round(high, 4),
                "recognition": {
                    "rate": _round(correct / counts.sum() if counts.sum() else np.nan),
                    "ci": [_round(rec_low), _round(rec_high)],
                    "n": int(counts.sum()),
                },
                "per_emotion": {
                    label: {
                        "rate": _round(diag[i] / row_totals[i, 0] if row_totals[i, 0] else np.nan),
                        "ci": [_round(per_low[i]), _round(per_high[i])],
                        "n": int(row_totals[i, 0]),
                    }
                    for i, label in enumerate(labels)
                },
                "chance": _round(1 / k),
                "kappa": {
                    "against_truth": _round(stats.cohen_kappa(counts)),
                    "between_raters": _round(stats.fleiss_kappa(per_item)),
                },
                "ci_method": ci_method,
            }
        return {"conditions": conditions}

    def csv_rows(self, result: dict) -> list[dict]:
        rows = []
        for condition, c in result["conditions"].items():
            for i, truth in enumerate(c["labels"]):
                for j, answer in enumerate(c["labels"]):
                    rows.append(
                        {
                            "condition": condition,
                            "true": truth,
                            "answer": answer,
                            "count": c["counts"][i][j],
                            "row_rate": c["rates"][i][j],
                            "ci_low": c["ci_low"][i][j],
                            "ci_high": c["ci_high"][i][j],
                        }
                    )
        return rows


ANALYSES = {a.kind: a for a in (PreferenceAnalysis(), RealismAnalysis(), EmotionAnalysis())}
