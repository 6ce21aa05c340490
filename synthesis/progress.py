"""How long work reports its progress: the library takes a ``Progress`` (or None) and never draws;
the commands pass tqdm bars (``synthesis.commands.progress``), the site its job counters."""

from __future__ import annotations

from typing import Protocol


class Progress(Protocol):
    def start(self, total: int) -> None:
        """The work has ``total`` steps."""

    def tick(self, n: int) -> None:
        """``n`` more steps are done."""
