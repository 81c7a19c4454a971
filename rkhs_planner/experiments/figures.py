"""Plot pieces the experiments share."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from .stats import sem  # noqa: E402


def figure(width: float, height: float, rows: int, cols: int) -> tuple[Figure, np.ndarray]:
    """A figure of rows x cols axes (no pyplot state: safe in worker processes)."""
    fig = Figure(figsize=(width, height))
    return fig, np.atleast_2d(fig.subplots(rows, cols))


def mean_curve(ax, data: np.ndarray, colour: str, label: str) -> None:
    """The mean over scenes (rows of data) per iteration, with a band of one s.e."""
    it = np.arange(data.shape[1])
    m = data.mean(0)
    e = np.array([sem(c) for c in data.T])
    ax.plot(it, m, "-o", ms=3, color=colour, label=label)
    ax.fill_between(it, m - e, m + e, color=colour, alpha=0.2)


def save(fig: Figure, path, dpi: int) -> None:
    """Lay out and write the figure."""
    fig.tight_layout()
    fig.savefig(path, dpi=dpi)
