"""Filters the results sections share: numbers and intervals that may be missing, p-values."""

from __future__ import annotations

from django import template

register = template.Library()

MISSING = "–"


@register.filter
def num(value):
    """A number, or a dash where there is none (no responses, not estimable)."""
    return MISSING if value is None else value


@register.filter
def interval(bounds):
    """``[low, high]`` with a dash for a missing end; one dash when both are missing."""
    if not bounds or all(b is None for b in bounds):
        return MISSING
    low, high = (MISSING if b is None else b for b in bounds)
    return f"[{low}, {high}]"


@register.filter
def pvalue(value):
    """A p-value as people read them: 0.0312, 0.0021, 1.4e-12 (never 0.000000000001399)."""
    if value is None:
        return MISSING
    value = float(value)
    if value >= 0.001:
        return f"{value:.3g}" if value < 0.1 else f"{value:.2f}"
    return f"{value:.1e}" if value > 0 else "< 1e-300"
