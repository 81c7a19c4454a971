"""A one-line progress bar on stderr for long sweeps."""

from __future__ import annotations

import sys
import time
from collections.abc import Iterable, Iterator


class Progress:
    """Counts steps towards a total and redraws `label [####    ] done/total  elapsed`."""

    def __init__(self, total: int, label: str, width: int = 30):
        self.total, self.label, self.width, self.done = max(total, 1), label, width, 0
        self.start = time.perf_counter()
        self._draw()

    def _draw(self) -> None:
        bar = "#" * (self.width * self.done // self.total)
        elapsed = time.perf_counter() - self.start
        line = f"\r{self.label} [{bar:<{self.width}}] {self.done}/{self.total} {elapsed:5.0f} s"
        print(line, end="", file=sys.stderr, flush=True)

    def step(self) -> None:
        self.done += 1
        self._draw()
        if self.done >= self.total:
            print(file=sys.stderr, flush=True)


def progress(items: Iterable, label: str) -> Iterator:
    """Yield items while drawing the bar; each item counts once it has been handled."""
    items = list(items)
    bar = Progress(len(items), label)
    for item in items:
        yield item
        bar.step()
