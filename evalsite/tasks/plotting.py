"""What the kinds' figures share: matplotlib without a display, imported only when a figure is drawn
(so that a worker serving participants never loads it), and the project's colours."""

from __future__ import annotations

PALETTE = {"first": "#1f5fbf", "none": "#b8c0cc", "second": "#d9822b"}
BAR = "#1f5fbf"
INK = "#1d2330"
MUTED = "#5b6475"
# Distinct colours for up to ten series (matplotlib's tab10, blue first), so that no two
# conditions of a figure share one.
SERIES = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"]


def pyplot():
    """matplotlib.pyplot on the Agg back end (render to files only)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def despine(ax) -> None:
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
