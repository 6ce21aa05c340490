"""Emotion recognition (the paper's Fig. 5): which of the six emotions a speaker expresses, from
video and audio, video only or audio only.

The analysis gives per system and condition the confusion matrix with an interval for every cell,
the recognition rate overall and per emotion, and Cohen's and Fleiss' kappas.
"""

from __future__ import annotations

import numpy as np

from evalsite.stats import inference, sequential
from evalsite.stats import power as sample_size
from evalsite.tasks import plotting
from evalsite.tasks.base import ALPHA, BehaviourParameter, Choice, PowerInput, TaskKind, rounded
from synthesis import EMOTIONS

CONDITION_NAMES = {"av": "video + audio", "video": "video only", "audio": "audio only"}


class EmotionKind(TaskKind):
    name = "emotion"
    label = "emotion recognition"
    choices = tuple(Choice(name, name.capitalize(), str(i + 1)) for i, name in enumerate(EMOTIONS))
    prompt = "Which emotion is the speaker expressing?"
    instructions = "You will see and/or hear a speaker saying a sentence. Choose the emotion they express."
    # Not "neutral", the first choice and the one an inattentive participant falls back on.
    trap_card_answer = "sad"
    offers_ci_choice = True
    power_inputs = (
        PowerInput("rate", "Expected recognition rate", "0.7"),
        PowerInput("half_width", "95% CI half-width", "0.05"),
        ALPHA,
    )
    default_behaviour = {"recognition": 0.7, "careless": 0.05}
    # One recognition rate, or one per condition.
    behaviour_parameters = {"recognition": BehaviourParameter(0, 1, keyed="either")}
    results_template = "tasks/emotion-results.html"

    def practice_feedback(self, item) -> str:
        """The practice clip's intended emotion, so the participant knows what the clips can do."""
        meant = f" The speaker meant to sound {item.emotion}." if item.emotion else ""
        return f"That was the practice item.{meant} The real items start now."

    # ---- analysis

    def analyse(
        self, table, *, rng: np.random.Generator, ci_method: str = "wilson", n_boot: int = 200, options=None
    ) -> dict:
        labels = list(EMOTIONS)
        k = len(labels)
        truth = np.array([labels.index(e) if e in labels else -1 for e in table.items.emotion], int)
        conditions, hits = {}, {}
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
            hits[key] = answer == true  # in arrival order, for the confidence sequence
            counts = np.bincount(true * k + answer, minlength=k * k).reshape(k, k)
            row_totals = counts.sum(axis=1, keepdims=True)
            low, high = inference.proportion_ci(counts, np.broadcast_to(row_totals, counts.shape), method=ci_method)
            correct = int(np.trace(counts))
            rec_low, rec_high = inference.proportion_ci(correct, counts.sum(), method=ci_method)
            diag = np.diag(counts)
            per_low, per_high = inference.proportion_ci(diag, row_totals[:, 0], method=ci_method)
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
                "rates": rounded(np.where(row_totals > 0, counts / np.maximum(row_totals, 1), np.nan), 4),
                "ci_low": rounded(low, 4),
                "ci_high": rounded(high, 4),
                "recognition": {
                    "rate": rounded(correct / counts.sum() if counts.sum() else np.nan),
                    "ci": [rounded(rec_low), rounded(rec_high)],
                    "n": int(counts.sum()),
                },
                "per_emotion": {
                    label: {
                        "rate": rounded(diag[i] / row_totals[i, 0] if row_totals[i, 0] else np.nan),
                        "ci": [rounded(per_low[i]), rounded(per_high[i])],
                        "n": int(row_totals[i, 0]),
                    }
                    for i, label in enumerate(labels)
                },
                "chance": rounded(1 / k),
                "kappa": {
                    "against_truth": rounded(inference.cohen_kappa(counts)),
                    "between_raters": rounded(inference.fleiss_kappa(per_item)),
                },
                "ci_method": ci_method,
            }
        alpha_each = 0.05 / max(len(conditions), 1)
        for key, correct in hits.items():
            low, high = sequential.proportion_cs(correct, alpha_each)
            conditions[key]["sequential"] = {
                "rate": [rounded(low), rounded(high)],
                "half_width": rounded((high - low) / 2),
            }
        return {
            "conditions": conditions,
            "sequential": {
                "method": "betting confidence sequence (Waudby-Smith and Ramdas 2023) of each recognition rate, valid "
                "at any time; each at alpha / number of conditions",
                "alpha_each": rounded(alpha_each, 6),
            },
        }

    stopping_rules = ("decided", "precision")

    def stopping_reason(self, result: dict, rule: str, precision: float | None) -> str | None:
        conditions = result["conditions"]
        if not conditions:
            return None
        intervals = {key: c["sequential"]["rate"] for key, c in conditions.items()}
        if rule == "precision":
            widest = max((high - low) / 2 for low, high in intervals.values())
            if widest <= precision:
                return f"every recognition rate is known within +-{precision:g} (widest +-{widest:.3f})"
        chance = 1 / len(EMOTIONS)
        if rule == "decided" and all(low > chance or high < chance for low, high in intervals.values()):
            return "every condition's recognition rate is decided against chance by its confidence sequence"
        return None

    csv_columns = ("condition", "true", "answer", "count", "row_rate", "ci_low", "ci_high")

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

    def results_context(self, result: dict) -> dict:
        return {"confusion": _confusion_rows(result)}

    def figures(self, result: dict) -> dict:
        conditions = result["conditions"]
        out = {
            f"confusion-{name.replace('/', '-')}": (lambda c=c, name=name: _confusion_figure(c, name))
            for name, c in conditions.items()
        }
        if conditions:
            out["recognition"] = lambda: _recognition_figure(result)
        return out

    # ---- simulated raters: right at a rate (per condition if given), otherwise another emotion

    def item_problems(self, *, role: str, first, second, emotion: str, expected) -> dict[str, str]:
        out = super().item_problems(role=role, first=first, second=second, emotion=emotion, expected=expected)
        if role == "test" and emotion not in EMOTIONS:
            out["emotion"] = "an emotion item needs its true emotion (the answer recognition is scored against)"
        elif role == "test" and first is not None and first.emotion and first.emotion != emotion:
            out["emotion"] = f"the clip was made as {first.emotion}, not {emotion}: give its own emotion"
        return out

    def simulated_answer(self, behaviour: dict, item, *, swapped: bool, rng: np.random.Generator) -> str:
        recognition = behaviour.get("recognition", 0.7)
        rate = recognition.get(item.condition, 0.7) if isinstance(recognition, dict) else float(recognition)
        if rng.random() < rate:
            return item.emotion
        return str(rng.choice([e for e in EMOTIONS if e != item.emotion]))

    def power(self, values: dict[str, float]) -> tuple[dict, str]:
        result = sample_size.recognition_ratings_needed(values["rate"], values["half_width"], alpha=values["alpha"])
        return result, "Ratings per condition for a Wilson interval of the recognition rate no wider than that."


def _confusion_rows(result: dict) -> list[dict]:
    """The confusion matrices laid out for the template: a row per true emotion."""
    out = []
    for name, c in result["conditions"].items():
        rows = [
            {
                "label": truth,
                "cells": [
                    {
                        "count": c["counts"][i][j],
                        "rate": c["rates"][i][j],
                        "low": c["ci_low"][i][j],
                        "high": c["ci_high"][i][j],
                        "diagonal": i == j,
                    }
                    for j in range(len(c["labels"]))
                ],
                "per_emotion": c["per_emotion"][truth],
            }
            for i, truth in enumerate(c["labels"])
        ]
        out.append({"condition": name, "labels": c["labels"], "rows": rows, "summary": c})
    return out


def _condition_label(name: str) -> str:
    """ "av" -> "video + audio"; "original/av" -> "original, video + audio"."""
    system, _, condition = name.rpartition("/")
    label = CONDITION_NAMES.get(condition, condition)
    return f"{system}, {label}" if system else label


def _confusion_figure(condition: dict, name: str):
    plt = plotting.pyplot()
    labels = condition["labels"]
    rates = np.array([[np.nan if v is None else v for v in row] for row in condition["rates"]], float)
    fig, ax = plt.subplots(figsize=(4.6, 4.0))
    image = ax.imshow(rates * 100, cmap="Blues", vmin=0, vmax=100)
    for i in range(len(labels)):
        for j in range(len(labels)):
            if not np.isnan(rates[i, j]):
                ax.text(
                    j,
                    i,
                    f"{rates[i, j] * 100:.0f}",
                    ha="center",
                    va="center",
                    color="white" if rates[i, j] > 0.55 else plotting.INK,
                    fontsize=9,
                )
    ax.set_xticks(range(len(labels)), labels, rotation=45, ha="right")
    ax.set_yticks(range(len(labels)), labels)
    ax.set_xlabel("answer")
    ax.set_ylabel("true emotion")
    rec = condition["recognition"]
    ax.set_title(f"{_condition_label(name)}: {100 * (rec['rate'] or 0):.0f}% recognised (n={rec['n']})", fontsize=10)
    fig.colorbar(image, ax=ax, fraction=0.046, pad=0.04, label="% of row")
    return fig


def _recognition_figure(emotion: dict):
    plt = plotting.pyplot()
    conditions = list(emotion["conditions"])
    labels = emotion["conditions"][conditions[0]]["labels"]
    width = 0.8 / len(conditions)
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    for c, name in enumerate(conditions):
        per = emotion["conditions"][name]["per_emotion"]
        rates = np.array([per[e]["rate"] or 0 for e in labels]) * 100
        low = rates - np.array([(per[e]["ci"][0] or 0) for e in labels]) * 100
        high = np.array([(per[e]["ci"][1] or 0) for e in labels]) * 100 - rates
        x = np.arange(len(labels)) + (c - (len(conditions) - 1) / 2) * width
        ax.bar(
            x,
            rates,
            width,
            yerr=[low, high],
            capsize=2,
            color=plotting.SERIES[c % len(plotting.SERIES)],
            label=_condition_label(name),
        )
    ax.axhline(
        100 * emotion["conditions"][conditions[0]]["chance"],
        color=plotting.MUTED,
        linestyle="--",
        linewidth=1,
        label="chance",
    )
    ax.set_xticks(range(len(labels)), labels)
    ax.set_ylim(0, 100)
    ax.set_ylabel("% recognised, 95% CI")
    ax.set_title("Recognition rate per emotion")
    # Below the axes: inside, the legend covered the tallest bars.
    ax.legend(
        fontsize=8, ncols=min(4, len(conditions) + 1), frameon=False, loc="upper center", bbox_to_anchor=(0.5, -0.1)
    )
    plotting.despine(ax)
    return fig


KIND = EmotionKind()
