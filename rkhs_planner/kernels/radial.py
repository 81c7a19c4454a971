"""The radial kernels of the paper: Gaussian and Laplacian."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit
from numpy.polynomial import hermite_e

from ..settings import VECTOR_APPLY
from .scalar import Stationary, as_grid, as_rows


@dataclass(frozen=True)
class _Radial(Stationary):
    """A stationary kernel of |s - t| / width."""

    width: float = 0.12

    def __post_init__(self):
        if not np.isfinite(self.width) or self.width <= 0:
            raise ValueError(f"kernel width must be positive, got {self.width}")


@dataclass(frozen=True)
class GaussianRBF(_Radial):
    """k(s, t) = exp(-(s - t)^2 / (2 width^2)) (the paper prints the exponent's sign wrong)."""

    def _gram(self, s, t, ds, dt) -> np.ndarray:
        x = np.subtract.outer(s, t) / self.width
        k = np.exp(-0.5 * x * x)
        n = ds + dt
        if n == 0:
            return k
        # d^n/du^n exp(-x^2/2) = (-1/w)^n He_n(x) exp(-x^2/2), and d/dt = -d/du.
        coef = np.zeros(n + 1)
        coef[n] = 1.0
        return (-1.0) ** dt * (-1.0 / self.width) ** n * hermite_e.hermeval(x, coef) * k

    def apply(self, s, t, A: np.ndarray, ds: int = 0, dt: int = 0) -> np.ndarray:
        """sum_j d^ds/ds^ds d^dt/dt^dt k(s_i, t_j) A_j for ds + dt <= 2 (higher orders
        through the Gram matrix): small products in one compiled pass, whose calls cost a
        microsecond where numpy's cost several; large ones through numpy, whose vectorized
        exp is twice as fast as the compiled scalar one. d/dt is -d/ds."""
        n = ds + dt
        if n > 2:
            return super().apply(s, t, A, ds, dt)
        s, t = as_grid(s, t)
        A = as_rows(A, t)
        if s.size * t.size < VECTOR_APPLY:
            out = _gaussian_apply(s, t, A, float(self.width), int(n))
        else:
            out = gaussian_products(s, t, A, float(self.width), n)
        return -out if dt % 2 else out


def gaussian_products(s, t, A, width: float, ds: int) -> np.ndarray:
    """`_gaussian_apply` through numpy's vectorized exp and a matrix product: faster from
    VECTOR_APPLY products on."""
    x = np.subtract.outer(s, t) / width
    k = np.exp(-0.5 * x * x)
    if ds:
        k *= (-1.0 / width) ** ds * (x if ds == 1 else x * x - 1.0)
    return k @ A


@njit(cache=True)
def _gaussian_apply(s, t, A, width, ds):
    """sum_j d^ds/ds^ds exp(-x^2 / 2) A_j, x = (s_i - t_j) / width, (len(s), D)."""
    out = np.zeros((s.size, A.shape[1]))
    _add_gaussian(out, s, t, A, width, ds)
    return out


@njit(cache=True)
def line_plus_gaussian(t, start, goal, times, coupled, width, order):
    """The straight line start -> goal plus sum_j k(t_i, times_j) coupled_j, or their
    order-th time derivative (order <= 2), for a Gaussian k of `width`: a kernel trajectory
    in K = k B with coupled = coeffs @ B, (len(t), D), in one compiled pass (below
    VECTOR_APPLY kernel products; `KernelTrajectory.__call__` takes `gaussian_products`
    from there on)."""
    out = np.empty((t.size, start.size))
    for i in range(t.size):
        for d in range(start.size):
            if order == 0:
                out[i, d] = start[d] + t[i] * (goal[d] - start[d])
            elif order == 1:
                out[i, d] = goal[d] - start[d]
            else:
                out[i, d] = 0.0
    _add_gaussian(out, t, times, coupled, width, order)
    return out


@njit(cache=True)
def gaussian_peak_bound(first, last, times, coupled, width):
    """(B, D) sum_j max over [first_b, last_b] of exp(-(t - times_j)^2 / (2 width^2)) times
    |coupled_jd|: each Gaussian at its peak over the interval (the point nearest its
    centre), a bound on |sum_j k(t, times_j) coupled_j| over the interval."""
    out = np.zeros((first.size, coupled.shape[1]))
    for b in range(first.size):
        for j in range(times.size):
            gap = max(first[b] - times[j], times[j] - last[b], 0.0) / width
            k = math.exp(-0.5 * gap * gap)
            for d in range(coupled.shape[1]):
                out[b, d] += k * abs(coupled[j, d])
    return out


@njit(cache=True)
def _add_gaussian(out, s, t, A, width, ds):
    """out += sum_j d^ds/ds^ds exp(-x^2 / 2) A_j, x = (s_i - t_j) / width: the derivative
    is (-1/width)^ds He_ds(x) exp(-x^2 / 2) with He_0 = 1, He_1 = x, He_2 = x^2 - 1."""
    scale = (-1.0 / width) ** ds
    for i in range(s.size):
        for j in range(t.size):
            x = (s[i] - t[j]) / width
            k = math.exp(-0.5 * x * x)
            if ds == 1:
                k *= x
            elif ds == 2:
                k *= x * x - 1.0
            k *= scale
            for d in range(A.shape[1]):
                out[i, d] += k * A[j, d]


@dataclass(frozen=True)
class LaplacianRBF(_Radial):
    """k(s, t) = exp(-|s - t| / width): continuous but not differentiable on the diagonal
    (derivatives there are taken as 0, the mean of the one-sided ones). Its mixed
    derivative holds a Dirac term, so it is refused rather than returned without it."""

    def _gram(self, s, t, ds, dt) -> np.ndarray:
        if ds and dt:
            raise ValueError(
                "the Laplacian kernel's mixed derivative d2k/dsdt holds a Dirac term at s = t "
                "(2 / width times delta(s - t)), so it is not a kernel function: "
                "Derivative(LaplacianRBF) is refused"
            )
        u = np.subtract.outer(s, t)
        k = np.exp(-np.abs(u) / self.width)
        if ds + dt == 0:
            return k
        sign = np.sign(u) / self.width
        return (-sign) ** ds * sign**dt * k
