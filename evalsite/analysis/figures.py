"""A study's figures from its results dict, drawn by its kind (``TaskKind.figures``) and saved as
PNG or SVG: preference bars (Table 1), realism means with CIs (Table 2), confusion-matrix heatmaps
and recognition bars with CI whiskers (Fig. 5)."""

from __future__ import annotations

import io

from evalsite.tasks import kind_of, plotting


def _figures(result: dict) -> dict:
    kind = result["study"]["kind"]
    return kind_of(kind).figures(result[kind])


def figure_names(result: dict) -> list[str]:
    return list(_figures(result))


def render(result: dict, name: str, fmt: str) -> bytes:
    """The figure ``name`` (one of ``figure_names``) as PNG or SVG bytes."""
    if fmt not in ("png", "svg"):
        raise ValueError(f"format {fmt!r} must be png or svg")
    draw = _figures(result).get(name)
    if draw is None:
        raise KeyError(name)
    fig = draw()
    out = io.BytesIO()
    # No timestamps in SVG metadata: the same results give the same file.
    fig.savefig(out, format=fmt, dpi=150, bbox_inches="tight", metadata={"Date": None} if fmt == "svg" else None)
    plotting.pyplot().close(fig)
    return out.getvalue()
