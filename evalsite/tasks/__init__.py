"""The task kinds: one module per kind declares everything that kind has (``base.TaskKind``).

The registry is filled from the ``EVALSITE_TASK_KINDS`` setting, a list of modules each with a
``KIND``; the model's choices, the OpenAPI document's enum, the spec rules, the pages and the
analysis all ask it, so that adding a kind means writing one module and naming it there.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterator, Mapping

from evalsite.tasks.base import Choice, PowerInput, TaskKind

BUILT_IN = ("evalsite.tasks.preference", "evalsite.tasks.realism", "evalsite.tasks.emotion")


class Registry(Mapping):
    """Kind name -> ``TaskKind``, in the order the setting names them; loaded on first use, so that
    settings are read only once Django has them."""

    def __init__(self):
        self._kinds: dict[str, TaskKind] | None = None

    def _loaded(self) -> dict[str, TaskKind]:
        if self._kinds is None:
            from django.conf import settings

            kinds: dict[str, TaskKind] = {}
            for path in getattr(settings, "EVALSITE_TASK_KINDS", BUILT_IN):
                kind = importlib.import_module(path).KIND
                if not kind.name.isidentifier():
                    raise ValueError(f"{path}: a task kind's name must be a word, not {kind.name!r}")
                kinds[kind.name] = kind
            self._kinds = kinds
        return self._kinds

    def __getitem__(self, name: str) -> TaskKind:
        return self._loaded()[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._loaded())

    def __len__(self) -> int:
        return len(self._loaded())

    def reload(self) -> None:
        """Read the setting again on next use (the tests' settings overrides call this)."""
        self._kinds = None


KINDS = Registry()


def kind_of(study) -> TaskKind:
    """The declared kind of a study (or of a kind name)."""
    return KINDS[study if isinstance(study, str) else study.kind]


def kind_choices() -> list[tuple[str, str]]:
    """The model field's choices: (name, label) of every registered kind."""
    return [(kind.name, kind.label) for kind in KINDS.values()]


__all__ = ["KINDS", "Choice", "PowerInput", "TaskKind", "kind_choices", "kind_of"]
