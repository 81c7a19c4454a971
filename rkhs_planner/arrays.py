"""Compiled array helpers shared by the kernels, trajectories and costs."""

from numba import njit


@njit(cache=True)
def scatter_add(out, index, values):
    """out[index[k]] += values[k] in order of k: numpy's add.at, without its per-call cost
    (same additions in the same order, so the same floating-point result)."""
    for k in range(index.size):
        for d in range(values.shape[1]):
            out[index[k], d] += values[k, d]
