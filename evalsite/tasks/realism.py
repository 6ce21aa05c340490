"""Realism rating (the paper's Table 2): how real one talking face looks, from 1 to 5.

The analysis gives each system's mean score with its t interval, and a mixed model with crossed
random intercepts for rater and sentence, with Holm-adjusted pairwise comparisons.
"""

from __future__ import annotations

import itertools

import numpy as np
from scipy.stats import norm

from evalsite.stats import inference, sequential
from evalsite.stats import power as sample_size
from evalsite.stats.mixed import fit_crossed
from evalsite.tasks import plotting
from evalsite.tasks.base import ALPHA, POWER, BehaviourParameter, Choice, PowerInput, TaskKind, p_value, rounded


class RealismKind(TaskKind):
    name = "realism"
    label = "realism rating (1-5)"
    choices = (
        Choice("1", "1 — completely unreal", "1"),
        Choice("2", "2", "2"),
        Choice("3", "3", "3"),
        Choice("4", "4", "4"),
        Choice("5", "5 — completely real", "5"),
    )
    prompt = "How real does this talking face look? 1 is completely unreal, 5 is completely real."
    instructions = (
        "You will see videos of a talking face. Rate how real each looks, from 1 (completely unreal) "
        "to 5 (completely real)."
    )
    power_inputs = (
        PowerInput("difference", "Difference in mean score", "0.3"),
        PowerInput("sd", "Standard deviation of scores", "1.0"),
        ALPHA,
        POWER,
    )
    default_behaviour = {"means": {}, "sd": 1.0, "careless": 0.05}
    behaviour_parameters = {"means": BehaviourParameter(1, 5, keyed="yes"), "sd": BehaviourParameter(0, 10)}
    results_template = "tasks/realism-results.html"

    # ---- analysis

    def analyse(
        self, table, *, rng: np.random.Generator, ci_method: str = "wilson", n_boot: int = 200, options=None
    ) -> dict:
        scores = table.answer + 1  # answers "1".."5" are codes 0..4
        # Systems as integer codes per response (comparing a million strings took most of a second).
        names, item_system = np.unique(np.array(table.items.first_system, dtype=str), return_inverse=True)
        present = sorted(set(item_system[table.item].tolist())) if table.n else []
        names = [str(names[c]) for c in present]
        system = np.searchsorted(present, item_system[table.item]) if table.n else np.zeros(0, int)
        systems = {}
        for code, name in enumerate(names):
            summary = inference.mean_ci(scores[system == code])
            systems[name] = {**{k: rounded(v) for k, v in summary.items()}, "n": summary["n"]}
        alpha_each = 0.05 / max(len(systems), 1)
        for code, summary in enumerate(systems.values()):
            low, high = sequential.scaled_mean_cs(scores[system == code], 1, 5, alpha_each)
            summary["sequential"] = {"mean": [rounded(low), rounded(high)], "half_width": rounded((high - low) / 2)}
        return {
            "systems": systems,
            "sequential": {
                "method": "betting confidence sequence (Waudby-Smith and Ramdas 2023) of each system's mean score on "
                "the bounded 1-5 scale, valid at any time; each at alpha / number of systems",
                "alpha_each": rounded(alpha_each, 6),
            },
            "mixed_model": self.mixed_model(table, scores, system, names),
        }

    stopping_rules = ("decided", "precision")

    def stopping_reason(self, result: dict, rule: str, precision: float | None) -> str | None:
        intervals = {name: s["sequential"]["mean"] for name, s in result["systems"].items()}
        if len(intervals) < 1:
            return None
        if rule == "precision":
            widest = max((high - low) / 2 for low, high in intervals.values())
            if widest <= precision:
                return f"every system's mean score is known within +-{precision:g} (widest +-{widest:.3f})"
        if rule == "decided" and len(intervals) >= 2:
            ordered = sorted(intervals.values())
            # Decided: the systems' intervals do not overlap, so their order is known.
            if all(a[1] < b[0] for a, b in itertools.pairwise(ordered)):
                return "the systems' mean scores are ordered: their confidence sequences no longer overlap"
        return None

    def mixed_model(self, table, scores, system, names) -> dict | None:
        """Score ~ system, with crossed random intercepts for rater and sentence (REML);
        ``system``: each response's code into ``names``."""
        if table.n < 10:
            return None
        _, rater = np.unique(table.session, return_inverse=True)
        _, item_sentence = np.unique(np.array(table.items.sentence, dtype=str), return_inverse=True)
        _, sentence = np.unique(item_sentence[table.item], return_inverse=True)
        n_raters, n_sentences = int(rater.max()) + 1, int(sentence.max()) + 1
        if n_raters < 2 or n_sentences < 2:
            return self.unidentified(scores, system, names, n_raters, n_sentences)
        design = (system[:, None] == np.arange(len(names))[None, :]).astype(float)
        fit = fit_crossed(scores.astype(float), design, rater, sentence)
        se = np.sqrt(np.diag(fit.cov_beta))
        z = float(norm.ppf(0.975))
        effects = {
            name: {
                "estimate": rounded(fit.beta[i]),
                "ci": [rounded(fit.beta[i] - z * se[i]), rounded(fit.beta[i] + z * se[i])],
            }
            for i, name in enumerate(names)
        }
        comparisons = []
        for i, j in itertools.combinations(range(len(names)), 2):
            difference = fit.beta[i] - fit.beta[j]
            variance = fit.cov_beta[i, i] + fit.cov_beta[j, j] - 2 * fit.cov_beta[i, j]
            p = float(2 * norm.sf(abs(difference) / np.sqrt(variance))) if variance > 0 else None
            comparisons.append({"systems": [names[i], names[j]], "difference": rounded(difference), "p_value": p})
        for c, p_holm in zip(comparisons, inference.holm([c["p_value"] for c in comparisons]), strict=True):
            c["p_value"], c["p_holm"] = p_value(c["p_value"]), p_value(p_holm)
        return {
            "formula": "score ~ 0 + system, random intercepts: rater, sentence (crossed); REML",
            "system_effects": effects,
            "pairwise": comparisons,
            "variance": {
                "rater": rounded(fit.var_rater),
                "sentence": rounded(fit.var_sentence),
                "residual": rounded(fit.sigma2),
            },
            "n_raters": n_raters,
            "n_sentences": n_sentences,
        }

    def unidentified(self, scores, system, names, n_raters: int, n_sentences: int) -> dict:
        """With one rater (or one sentence) that variance component is not identified: the model
        is not fitted, and the system effects are the t intervals of the means, said so."""
        missing = "rater" if n_raters < 2 else "sentence"
        effects = {}
        for code, name in enumerate(names):
            summary = inference.mean_ci(scores[system == code])
            effects[name] = {"estimate": rounded(summary["mean"]), "ci": [rounded(c) for c in summary["ci"]]}
        return {
            "formula": "not fitted: t intervals of the means instead",
            "system_effects": effects,
            "pairwise": [],
            "variance": None,
            "n_raters": n_raters,
            "n_sentences": n_sentences,
            "note": f"one {missing} only: the {missing} variance is not identified, so the mixed model falls back to "
            "the t interval of each mean",
        }

    csv_columns = ("system", "mean", "ci_low", "ci_high", "n", "sd", "mixed_estimate", "mixed_ci_low", "mixed_ci_high")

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

    def figures(self, result: dict) -> dict:
        return {"realism": lambda: _realism_figure(result)} if result["systems"] else {}

    # ---- simulated raters: a normal score per system, rounded and clipped to the scale

    def simulated_answer(self, behaviour: dict, item, *, swapped: bool, rng: np.random.Generator) -> str:
        mean = behaviour.get("means", {}).get(item.first.system.slug, 3.0)
        return str(int(np.clip(np.round(rng.normal(mean, float(behaviour.get("sd", 1.0)))), 1, 5)))

    def power(self, values: dict[str, float]) -> tuple[dict, str]:
        result = sample_size.realism_raters_needed(
            values["difference"], values["sd"], alpha=values["alpha"], power=values["power"]
        )
        return result, "Ratings per system, two-sided t test between two systems."


def _realism_figure(realism: dict):
    plt = plotting.pyplot()
    systems = list(realism["systems"])
    means = [realism["systems"][s]["mean"] or 0 for s in systems]
    lows = [m - (realism["systems"][s]["ci"][0] or m) for s, m in zip(systems, means, strict=True)]
    highs = [(realism["systems"][s]["ci"][1] or m) - m for s, m in zip(systems, means, strict=True)]
    fig, ax = plt.subplots(figsize=(max(4, 0.9 * len(systems) + 1.5), 3.6))
    ax.bar(
        range(len(systems)), means, color=plotting.BAR, yerr=[lows, highs], capsize=4, error_kw={"ecolor": plotting.INK}
    )
    ax.set_xticks(range(len(systems)), systems, rotation=20, ha="right")
    ax.set_ylim(1, 5)
    ax.set_ylabel("mean realism (1 unreal - 5 real), 95% CI")
    ax.set_title("Realism")
    plotting.despine(ax)
    return fig


KIND = RealismKind()
