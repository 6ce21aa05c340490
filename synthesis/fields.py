"""Field-by-field checks of the JSON files the package reads (corpus.json, voice.json).

A file written by another tool, edited by hand or damaged must be refused with a message that
names the file, the field and what was wrong, before any work starts: a ``KeyError`` or a
``TypeError`` deep inside training says none of that.
"""

from __future__ import annotations

import math
from pathlib import Path

from synthesis.errors import ModelFileError

_MISSING = object()


class FieldChecker:
    """Checks of one file's fields; every failure is a ``ModelFileError`` naming the file.

    Parameters
    ----------
    source : path of the file, shown in messages.
    remedy : what to do about a bad file ("record the corpus again").
    """

    def __init__(self, source: Path | str, remedy: str):
        self.source, self.remedy = source, remedy

    def fail(self, field: str, problem: str) -> ModelFileError:
        return ModelFileError(f"{self.source}: {field} {problem}: {self.remedy}")

    def mapping(self, value, field: str = "the file") -> dict:
        if not isinstance(value, dict):
            raise self.fail(field, f"is {_kind(value)}, not a JSON object")
        return value

    def get(self, obj: dict, key: str, types: type | tuple, where: str = "", *, optional: bool = False):
        """``obj[key]`` if it has one of ``types`` (None when optional and absent or null)."""
        value = obj.get(key, _MISSING)
        field = f"{where}{key}"
        if value is _MISSING or value is None:
            if optional:
                return None
            raise self.fail(field, "is missing" if value is _MISSING else "is null")
        # bool is an int in Python, never a count or a rate in these files.
        if not isinstance(value, types) or (isinstance(value, bool) and bool not in _as_tuple(types)):
            raise self.fail(field, f"is {_kind(value)} {_short(value)}, expected {_names(types)}")
        return value

    def number(
        self, obj: dict, key: str, low: float, high: float, where: str = "", *, integer: bool = False
    ) -> float | int:
        """A finite number (a whole one if ``integer``) within [low, high]."""
        value = self.get(obj, key, int if integer else (int, float), where)
        if not (math.isfinite(value) and low <= value <= high):
            raise self.fail(f"{where}{key}", f"is {value!r}, expected {low:g} to {high:g}")
        return value

    def choice(self, obj: dict, key: str, choices, where: str = "") -> str:
        value = self.get(obj, key, str, where)
        if value not in choices:
            raise self.fail(f"{where}{key}", f"is {value!r}, expected one of {', '.join(choices)}")
        return value

    def strings(self, obj: dict, key: str, where: str = "", *, optional: bool = False) -> list[str]:
        value = self.get(obj, key, list, where, optional=optional)
        if value is None:
            return []
        if not all(isinstance(v, str) for v in value):
            raise self.fail(f"{where}{key}", "must be a list of strings")
        return value


def _as_tuple(types) -> tuple:
    return types if isinstance(types, tuple) else (types,)


def _names(types) -> str:
    names = {int: "an integer", float: "a number", str: "a string", list: "a list", dict: "an object"}
    return " or ".join(names.get(t, t.__name__) for t in _as_tuple(types))


def _kind(value) -> str:
    return {list: "a list", dict: "an object", str: "a string", bool: "a boolean", type(None): "null"}.get(
        type(value), "a number" if isinstance(value, (int, float)) else type(value).__name__
    )


def _short(value) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."
