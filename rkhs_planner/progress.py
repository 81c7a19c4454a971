"""Progress bars on stderr for long sweeps, by tqdm (rate, ETA, and sparse plain lines when
stderr is not a terminal, as in CI logs)."""

from __future__ import annotations

import sys
from collections.abc import Iterable, Iterator

from tqdm import tqdm

NOT_A_TERMINAL_INTERVAL = 10.0  # s between lines when stderr is a log, not a terminal


def _options(label: str) -> dict:
    terminal = sys.stderr.isatty()
    return {
        "desc": label,
        "file": sys.stderr,
        "mininterval": 0.1 if terminal else NOT_A_TERMINAL_INTERVAL,
        "ascii": not terminal,
        "dynamic_ncols": terminal,
    }


class Progress:
    """A bar counting `total` steps; `step()` after each."""

    def __init__(self, total: int, label: str):
        self._bar = tqdm(total=max(total, 1), **_options(label))

    def step(self) -> None:
        """Count one step done; the bar closes at its total."""
        self._bar.update(1)
        if self._bar.n >= self._bar.total:
            self._bar.close()


def progress(items: Iterable, label: str) -> Iterator:
    """Yield items while the bar counts them (each once it has been handled)."""
    items = list(items)
    bar = Progress(len(items), label)
    for item in items:
        yield item
        bar.step()
