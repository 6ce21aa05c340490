"""tqdm progress bars for the commands, on standard error."""

from __future__ import annotations

from collections.abc import Callable


def frame_bar(description: str) -> Callable[[int, int], Callable[[int], None]]:
    """A ``progress(total, n_items)`` factory returning a tick callback, as the recorders expect."""
    from tqdm import tqdm

    def start(total: int, n_items: int) -> Callable[[int], None]:
        bar = tqdm(total=total, unit="frame", desc=f"{description} ({n_items} clips)", dynamic_ncols=True)

        def tick(n: int) -> None:
            bar.update(n)
            if bar.n >= bar.total:
                bar.close()

        return tick

    return start


class CountBar:
    """A tqdm bar whose total is set when the work knows it (``start(total)``), ticked by ``tick(n)``."""

    def __init__(self, description: str, unit: str):
        self.description, self.unit, self._bar = description, unit, None

    def start(self, total: int) -> None:
        from tqdm import tqdm

        self._bar = tqdm(total=total or None, unit=self.unit, desc=self.description, dynamic_ncols=True)

    def tick(self, n: int) -> None:
        if self._bar is not None:
            self._bar.update(n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()

    def __enter__(self) -> CountBar:
        return self

    def __exit__(self, *exc) -> None:
        # Closed before an error propagates, so the error is the last line on the terminal.
        self.close()
