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
