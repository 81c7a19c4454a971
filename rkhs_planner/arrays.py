"""Compiled array helpers shared by the kernels, trajectories and costs."""

import numpy as np
from numba import njit


@njit(cache=True)
def scatter_add(out, index, values):
    """out[index[k]] += values[k] in order of k: numpy's add.at, without its per-call cost
    (same additions in the same order, so the same floating-point result)."""
    for k in range(index.size):
        for d in range(values.shape[1]):
            out[index[k], d] += values[k, d]


@njit(cache=True)
def merge_support(times, coeffs, new_times, new_coeffs, tol):
    """The support times (sorted) and coefficients of two kernel expansions added: both
    sets of times in one stable sort, times within `tol` of the one before merged into one
    (the first of them kept), their coefficients summed in that order."""
    all_t = np.concatenate((times, new_times))
    all_c = np.concatenate((coeffs, new_coeffs))
    order = np.argsort(all_t, kind="mergesort")
    out_t = np.empty(all_t.size)
    out_c = np.zeros((all_t.size, all_c.shape[1]))
    n, last = -1, 0.0
    for k in range(order.size):
        i = order[k]
        if n < 0 or all_t[i] - last > tol:
            n += 1
            out_t[n] = all_t[i]
        last = all_t[i]
        for d in range(all_c.shape[1]):
            out_c[n, d] += all_c[i, d]
    return out_t[: n + 1].copy(), out_c[: n + 1].copy()
