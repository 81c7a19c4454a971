"""The workspace cost c(d) of a signed distance and the max reduce over trajectory sections."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def hinge(d: np.ndarray, eps) -> tuple[np.ndarray, np.ndarray]:
    """CHOMP's smooth hinge and its derivative dc/dd.

    c = -d + eps/2 inside (d < 0), (d - eps)^2 / (2 eps) within the margin, 0 beyond eps.
    """
    d = np.asarray(d, dtype=float)
    eps = np.broadcast_to(np.asarray(eps, dtype=float), d.shape)
    c = np.where(d < 0.0, -d + 0.5 * eps, np.where(d < eps, (d - eps) ** 2 / (2.0 * eps), 0.0))
    dc = np.where(d < 0.0, -1.0, np.where(d < eps, (d - eps) / eps, 0.0))
    return c, dc


@dataclass(frozen=True)
class MaxPoints:
    """The max reduce: in each of N_x sections of the sample times, the (time, body point)
    pair of largest cost, if that cost is positive. Indices into a (S, M) cost array."""

    sample: np.ndarray  # (k,) index of the time sample
    body: np.ndarray  # (k,) index of the body point
    cost: np.ndarray  # (k,)


def max_points(cost: np.ndarray, n_sections: int) -> MaxPoints:
    """One max-violation point per section of the time samples (rows of `cost`)."""
    S = cost.shape[0]
    edges = np.linspace(0, S, min(n_sections, S) + 1).round().astype(int)
    samples, bodies, values = [], [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        block = cost[lo:hi]
        s, m = np.unravel_index(np.argmax(block), block.shape)
        if block[s, m] > 0.0:
            samples.append(lo + s)
            bodies.append(m)
            values.append(block[s, m])
    return MaxPoints(np.array(samples, dtype=int), np.array(bodies, dtype=int), np.array(values))
