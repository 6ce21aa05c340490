"""Side-by-side preference (the paper's Table 1): which of two videos looks more natural.

Items are pairs of systems, shown in counterbalanced order; on screen a rater answers left, right or
no preference, analysed as first, second or none. The analysis gives per pair the vote shares with
exact binomial tests (Holm across pairs), per emotion too, and a Bradley-Terry-Davidson ranking.
"""

from __future__ import annotations

import numpy as np
from scipy.stats import norm

from evalsite.stats import inference, ranking, sequential
from evalsite.stats import power as sample_size
from evalsite.tasks import plotting
from evalsite.tasks.base import (
    ALPHA,
    POWER,
    BehaviourParameter,
    Choice,
    PowerInput,
    TaskKind,
    p_value,
    percent,
    rounded,
)
from synthesis import EMOTIONS


class PreferenceKind(TaskKind):
    name = "preference"
    label = "side-by-side preference"
    slots = ("left", "right")
    choices = (
        Choice("left", "Left is better", "1"),
        Choice("none", "No preference", "2"),
        Choice("right", "Right is better", "3"),
    )
    prompt = "Which video looks more natural? Watch both to the end, then choose."
    instructions = (
        "You will see two videos of a talking face saying the same sentence. Watch both, then "
        "say which looks more natural, or that you have no preference."
    )
    canonical_answers = ("first", "second", "none")
    counterbalanced = True
    power_inputs = (
        PowerInput("split", "Share of decisive votes for the better system", "0.6"),
        PowerInput("tie_share", "Share of “no preference” votes", "0.2"),
        ALPHA,
        POWER,
    )
    default_behaviour = {"strengths": {}, "ties": 0.5, "careless": 0.05}
    # Bradley-Terry log-strengths by system; Davidson's tie parameter.
    behaviour_parameters = {"strengths": BehaviourParameter(-20, 20, keyed="yes"), "ties": BehaviourParameter(0, 100)}
    analysis_options = {"ties": ("omit", "split", "half")}
    results_template = "tasks/preference-results.html"

    def canonical(self, answer: str, *, swapped: bool) -> str:
        if answer == "none":
            return "none"
        on_left = answer == "left"
        # Not swapped: the item's first stimulus is on the left.
        return "first" if on_left != swapped else "second"

    def on_screen(self, canonical: str, *, swapped: bool) -> str:
        if canonical == "none":
            return "none"
        return "left" if (canonical == "first") != swapped else "right"

    def slot_stimuli(self, item, *, swapped: bool):
        first, second = (item.second, item.first) if swapped else (item.first, item.second)
        return [("left", first), ("right", second)]

    def trap_expected(self, card_answer: str) -> list[str]:
        # A preference trap's card says "choose this video": it is always the first stimulus.
        return ["first"]

    # ---- analysis

    def pair_counts(self, table) -> dict[tuple[str, str], np.ndarray]:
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

    def analyse(
        self, table, *, rng: np.random.Generator, ci_method: str = "wilson", n_boot: int = 200, options=None
    ) -> dict:
        ties = self.option_values(options)["ties"]
        emotions = np.array(table.items.emotion)
        pairs = []
        pair_rows = self.pair_counts(table)
        for (a, b), rows in pair_rows.items():
            answers = table.answer[rows]
            counts = self.counts(answers)
            by_emotion = {}
            for emotion in [e for e in EMOTIONS if e in set(emotions)]:
                mine = rows[emotions[table.item[rows]] == emotion]
                c = self.counts(table.answer[mine])
                by_emotion[emotion] = {
                    "counts": c,
                    "percent": dict(zip(c, percent(np.array(list(c.values()))), strict=True)),
                    "p_value": pair_test(c, ties),
                }
            pairs.append(
                {
                    "systems": [a, b],
                    "n": int(len(rows)),
                    "counts": counts,
                    "percent": dict(zip(counts, percent(np.array(list(counts.values()))), strict=True)),
                    "p_value": pair_test(counts, ties),
                    "by_emotion": by_emotion,
                    # Order effects: how often the left-hand video won, whatever the system.
                    "left_chosen": int(
                        ((answers == 0) & ~table.swapped[rows]).sum() + ((answers == 1) & table.swapped[rows]).sum()
                    ),
                }
            )
        # Holm over each family a table reports: the pairs, and the pairs x emotions.
        for pair, p_holm in zip(pairs, inference.holm([p["p_value"] for p in pairs]), strict=True):
            pair["p_value"], pair["p_holm"] = p_value(pair["p_value"]), p_value(p_holm)
        cells = [cell for pair in pairs for cell in pair["by_emotion"].values()]
        for cell, p_holm in zip(cells, inference.holm([c["p_value"] for c in cells]), strict=True):
            cell["p_value"], cell["p_holm"] = p_value(cell["p_value"]), p_value(p_holm)
        alpha_each = 0.05 / max(len(pairs), 1)
        for pair, rows in zip(pairs, pair_rows.values(), strict=True):
            votes = table.answer[rows]  # in arrival order
            decisive = votes[votes != NO_PREFERENCE] == FIRST
            low, high = sequential.proportion_cs(decisive, alpha_each)
            favours = pair["systems"][0] if low > 0.5 else pair["systems"][1] if high < 0.5 else None
            pair["sequential"] = {"share_first": [rounded(low), rounded(high)], "decided": favours is not None}
            pair["sequential"]["favours"] = favours
        return {
            "pairs": pairs,
            "sequential": {
                "method": SEQUENTIAL_METHOD,
                "alpha_each": rounded(alpha_each, 6),
                "all_decided": bool(pairs) and all(p["sequential"]["decided"] for p in pairs),
            },
            "ties": {"mode": ties, "test": TIE_TESTS[ties]},
            "multiple_comparisons": {
                "pairs": f"Holm over the {len(pairs)} pairs",
                "by_emotion": f"Holm over the {sum(c['p_value'] is not None for c in cells)} pair x emotion tests",
            },
            "ranking": self.ranking(pairs, rng=rng, n_boot=n_boot),
        }

    def ranking(self, pairs: list[dict], *, rng: np.random.Generator, n_boot: int) -> dict | None:
        """Bradley-Terry-Davidson strengths with bootstrap 95% intervals (three systems or more),
        with what cannot be estimated said so (``evalsite.stats.ranking``)."""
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
        fit = ranking.davidson_ranking(wins, ties, n_boot=n_boot, rng=rng)
        several_parts = len(fit["tie_parameter"]) > 1

        def order(row):  # part by part, best first: unbounded above, the estimates, then the rest
            group = 0 if row["unbounded"] == "above" else 1 if row["log_strength"] is not None else 2
            return (row["part"], group, -(row["log_strength"] or 0.0))

        rows = []
        for row in sorted(fit["rows"], key=order):
            out = {
                "system": systems[row["index"]],
                "log_strength": rounded(row["log_strength"]),
                "ci": [rounded(row["ci"][0]), rounded(row["ci"][1])],
            }
            if row["unbounded"]:
                out["unbounded"] = row["unbounded"]
            if several_parts:
                out["part"] = row["part"] + 1
            rows.append(out)
        ties_fitted = [rounded(nu) for nu in fit["tie_parameter"]]
        result = {
            "model": "Bradley-Terry with ties (Davidson 1970); log-strengths centred on zero",
            "systems": rows,
            "tie_parameter": ties_fitted if several_parts else (ties_fitted[0] if ties_fitted else None),
            "bootstrap_replicates": n_boot,
        }
        if fit["notes"]:
            result["notes"] = fit["notes"]
        return result

    csv_columns = (
        "first",
        "second",
        "emotion",
        "n_first",
        "n_second",
        "n_none",
        "percent_first",
        "percent_second",
        "percent_none",
        "p_value",
        "p_holm",
    )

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

    def results_context(self, result: dict) -> dict:
        return {"tie_modes": self.analysis_options["ties"]}

    stopping_rules = ("decided", "precision")

    def stopping_reason(self, result: dict, rule: str, precision: float | None) -> str | None:
        pairs = result["pairs"]
        if not pairs:
            return None
        if rule == "decided" and result["sequential"]["all_decided"]:
            return f"every one of the {len(pairs)} pairs is decided by its confidence sequence"
        if rule == "precision":
            widths = [(p["sequential"]["share_first"][1] - p["sequential"]["share_first"][0]) / 2 for p in pairs]
            if max(widths) <= precision:
                return f"every pair's share is known within +-{precision:g} (widest +-{max(widths):.3f})"
        return None

    def settled_items(self, result: dict, items) -> list[int]:
        decided = {tuple(p["systems"]) for p in result["pairs"] if p["sequential"]["decided"]}
        return [item.pk for item in items if (item.first.system.slug, item.second.system.slug) in decided]

    def figures(self, result: dict) -> dict:
        return {"preference": lambda: _preference_figure(result)} if result["pairs"] else {}

    # ---- simulated raters: Davidson's model with log-strengths per system

    def simulated_answer(self, behaviour: dict, item, *, swapped: bool, rng: np.random.Generator) -> str:
        strengths = behaviour.get("strengths", {})
        a, b = np.exp(strengths.get(item.first.system.slug, 0.0)), np.exp(strengths.get(item.second.system.slug, 0.0))
        nu = float(behaviour.get("ties", 0.5))
        tie = nu * np.sqrt(a * b)
        outcome = rng.choice(3, p=np.array([a, b, tie]) / (a + b + tie))
        if outcome == 2:
            return "none"
        return "left" if (outcome == 0) != swapped else "right"

    def power(self, values: dict[str, float]) -> tuple[dict, str]:
        result = sample_size.preference_votes_needed(
            values["split"], tie_share=values["tie_share"], alpha=values["alpha"], power=values["power"]
        )
        return result, "Votes per pair of systems, exact two-sided binomial test of the decisive votes."


# Codes of the canonical answers (first, second, none) in a ResponseTable.
FIRST, SECOND, NO_PREFERENCE = 0, 1, 2

SEQUENTIAL_METHOD = (
    "betting confidence sequence (Waudby-Smith and Ramdas 2023) of the share of decisive votes for the first "
    "system, valid at any time the study is looked at or stopped; each at alpha / number of pairs"
)

TIE_TESTS = {
    "omit": "exact two-sided binomial test of the first system's votes against the second's; ties left out",
    "split": "ties shared out evenly between the two systems (an odd one left out), then the exact binomial test",
    "half": "each tie counts as half a vote for each system; two-sided z test of that share against 0.5 with "
    "variance 0.25 / n (conservative: a tie varies less than a vote)",
}


def pair_test(counts: dict, ties: str) -> float | None:
    """The two-sided p-value of one pair's (or cell's) votes under the ``ties`` rule; None without votes."""
    first, second, none = counts["first"], counts["second"], counts["none"]
    if ties == "split":
        return inference.binomial_p(first + none // 2, second + none // 2)
    if ties == "half":
        n = first + second + none
        if n == 0:
            return None
        share = (first + none / 2) / n
        return float(2 * norm.sf(abs(share - 0.5) / np.sqrt(0.25 / n)))
    return inference.binomial_p(first, second)


def _stars(p_holm: float | None) -> str:
    if p_holm is None:
        return ""
    return "***" if p_holm < 0.001 else "**" if p_holm < 0.01 else "*" if p_holm < 0.05 else ""


def _preference_figure(preference: dict):
    plt = plotting.pyplot()
    pairs = preference["pairs"]
    fig, ax = plt.subplots(figsize=(7, 0.55 * len(pairs) + 1.2))
    for row, pair in enumerate(pairs):
        left = 0.0
        for key in ("first", "none", "second"):
            width = pair["percent"][key] or 0
            ax.barh(row, width, left=left, color=plotting.PALETTE[key], edgecolor="white")
            if width >= 6:
                ax.text(
                    left + width / 2,
                    row,
                    f"{width:.0f}",
                    ha="center",
                    va="center",
                    color="white" if key != "none" else plotting.INK,
                    fontsize=9,
                )
            left += width
        ax.text(101, row, _stars(pair["p_holm"]), va="center", fontsize=10)
    ax.set_yticks(range(len(pairs)), [f"{p['systems'][0]} vs {p['systems'][1]}" for p in pairs])
    ax.invert_yaxis()
    ax.set_xlim(0, 106)
    ax.set_xlabel("% of votes: first system | no preference | second system  (* Holm-corrected p < .05)")
    ax.set_title("Pairwise preference")
    plotting.despine(ax)
    return fig


KIND = PreferenceKind()
