"""The paper's figures from a results dict: preference bars (Table 1), realism means with CIs
(Table 2), confusion-matrix heatmaps and recognition bars with CI whiskers (Fig. 5)."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")  # no display: render to files only
import matplotlib.pyplot as plt
import numpy as np

PALETTE = {"first": "#1f5fbf", "none": "#b8c0cc", "second": "#d9822b"}
CONDITION_NAMES = {"av": "video + audio", "video": "video only", "audio": "audio only"}


def figure_names(result: dict) -> list[str]:
    kind = result["study"]["kind"]
    if kind == "preference":
        return ["preference"] if result["preference"]["pairs"] else []
    if kind == "realism":
        return ["realism"] if result["realism"]["systems"] else []
    conditions = result["emotion"]["conditions"]
    return [f"confusion-{c.replace('/', '-')}" for c in conditions] + (["recognition"] if conditions else [])


def render(result: dict, name: str, fmt: str) -> bytes:
    """The figure ``name`` (one of ``figure_names``) as PNG or SVG bytes."""
    if fmt not in ("png", "svg"):
        raise ValueError(f"format {fmt!r} must be png or svg")
    if name not in figure_names(result):
        raise KeyError(name)
    kind = result["study"]["kind"]
    if kind == "preference":
        fig = _preference(result["preference"])
    elif kind == "realism":
        fig = _realism(result["realism"])
    elif name == "recognition":
        fig = _recognition(result["emotion"])
    else:
        fig = _confusion(
            result["emotion"]["conditions"][name.removeprefix("confusion-")], name.removeprefix("confusion-")
        )
    out = io.BytesIO()
    # No timestamps in SVG metadata: the same results give the same file.
    fig.savefig(out, format=fmt, dpi=150, bbox_inches="tight", metadata={"Date": None} if fmt == "svg" else None)
    plt.close(fig)
    return out.getvalue()


def _preference(preference: dict):
    pairs = preference["pairs"]
    fig, ax = plt.subplots(figsize=(7, 0.55 * len(pairs) + 1.2))
    for row, pair in enumerate(pairs):
        left = 0.0
        for key in ("first", "none", "second"):
            width = pair["percent"][key] or 0
            ax.barh(row, width, left=left, color=PALETTE[key], edgecolor="white")
            if width >= 6:
                ax.text(
                    left + width / 2,
                    row,
                    f"{width:.0f}",
                    ha="center",
                    va="center",
                    color="white" if key != "none" else "#1d2330",
                    fontsize=9,
                )
            left += width
        stars = (
            ""
            if pair["p_holm"] is None
            else "***"
            if pair["p_holm"] < 0.001
            else "**"
            if pair["p_holm"] < 0.01
            else "*"
            if pair["p_holm"] < 0.05
            else ""
        )
        ax.text(101, row, stars, va="center", fontsize=10)
    ax.set_yticks(range(len(pairs)), [f"{p['systems'][0]} vs {p['systems'][1]}" for p in pairs])
    ax.invert_yaxis()
    ax.set_xlim(0, 106)
    ax.set_xlabel("% of votes: first system | no preference | second system  (* Holm-corrected p < .05)")
    ax.set_title("Pairwise preference")
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    return fig


def _realism(realism: dict):
    systems = list(realism["systems"])
    means = [realism["systems"][s]["mean"] or 0 for s in systems]
    lows = [m - (realism["systems"][s]["ci"][0] or m) for s, m in zip(systems, means, strict=True)]
    highs = [(realism["systems"][s]["ci"][1] or m) - m for s, m in zip(systems, means, strict=True)]
    fig, ax = plt.subplots(figsize=(max(4, 0.9 * len(systems) + 1.5), 3.6))
    ax.bar(range(len(systems)), means, color="#1f5fbf", yerr=[lows, highs], capsize=4, error_kw={"ecolor": "#1d2330"})
    ax.set_xticks(range(len(systems)), systems, rotation=20, ha="right")
    ax.set_ylim(1, 5)
    ax.set_ylabel("mean realism (1 unreal - 5 real), 95% CI")
    ax.set_title("Realism")
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    return fig


def _confusion(condition: dict, name: str):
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
                    color="white" if rates[i, j] > 0.55 else "#1d2330",
                    fontsize=9,
                )
    ax.set_xticks(range(len(labels)), labels, rotation=45, ha="right")
    ax.set_yticks(range(len(labels)), labels)
    ax.set_xlabel("answer")
    ax.set_ylabel("true emotion")
    rec = condition["recognition"]
    ax.set_title(
        f"{CONDITION_NAMES.get(name, name)}: {100 * (rec['rate'] or 0):.0f}% recognised (n={rec['n']})", fontsize=10
    )
    fig.colorbar(image, ax=ax, fraction=0.046, pad=0.04, label="% of row")
    return fig


def _recognition(emotion: dict):
    conditions = list(emotion["conditions"])
    labels = emotion["conditions"][conditions[0]]["labels"]
    width = 0.8 / len(conditions)
    fig, ax = plt.subplots(figsize=(7.5, 3.6))
    colours = ["#1f5fbf", "#d9822b", "#5b8c5a", "#8c5a8c"]
    for c, name in enumerate(conditions):
        per = emotion["conditions"][name]["per_emotion"]
        rates = np.array([per[e]["rate"] or 0 for e in labels]) * 100
        low = rates - np.array([(per[e]["ci"][0] or 0) for e in labels]) * 100
        high = np.array([(per[e]["ci"][1] or 0) for e in labels]) * 100 - rates
        x = np.arange(len(labels)) + (c - (len(conditions) - 1) / 2) * width
        ax.bar(
            x, rates, width, yerr=[low, high], capsize=2, color=colours[c % 4], label=CONDITION_NAMES.get(name, name)
        )
    ax.axhline(
        100 * emotion["conditions"][conditions[0]]["chance"],
        color="#5b6475",
        linestyle="--",
        linewidth=1,
        label="chance",
    )
    ax.set_xticks(range(len(labels)), labels)
    ax.set_ylim(0, 100)
    ax.set_ylabel("% recognised, 95% CI")
    ax.set_title("Recognition rate per emotion")
    ax.legend(fontsize=8, ncols=2, frameon=False)
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    return fig
