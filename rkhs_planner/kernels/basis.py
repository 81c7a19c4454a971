"""Kernels of a finite basis: cubic B-splines, and CHOMP's waypoints as an RKHS."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import njit
from scipy.interpolate import BSpline

from ..arrays import scatter_add
from .scalar import Kernel, as_grid, as_rows, as_times


@dataclass(frozen=True)
class CubicBSpline(Kernel):
    """k(s, t) = sum_i phi_i(s) phi_i(t) over n cubic B-splines on uniform clamped knots.

    A finite-dimensional RKHS: f = sum_i c_i phi_i with norm |c|^2, so the basis functions
    are orthonormal and k(., t) reproduces every f in their span.
    """

    n_basis: int = 12

    def __post_init__(self):
        if self.n_basis < 4:
            raise ValueError("a cubic B-spline kernel needs at least 4 basis functions")

    @cached_property
    def basis(self) -> BSpline:
        """The n_basis cubic B-splines as one vector-valued spline."""
        interior = np.linspace(0.0, 1.0, self.n_basis - 2)
        knots = np.concatenate([[0.0] * 3, interior, [1.0] * 3])
        return BSpline(knots, np.eye(self.n_basis), 3, extrapolate=False)

    def features(self, t, order: int = 0) -> np.ndarray:
        """(len(t), n_basis) values of the basis functions or their derivatives."""
        t = np.clip(as_times(t), 0.0, 1.0)
        spline = self.basis.derivative(order) if order else self.basis
        return np.nan_to_num(spline(t))

    def _gram(self, s, t, ds, dt) -> np.ndarray:
        return self.features(s, ds) @ self.features(t, dt).T

    def diag(self, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        return np.einsum("ij,ij->i", self.features(t, ds), self.features(t, dt))


@dataclass(frozen=True)
class WaypointMetric(Kernel):
    """CHOMP's waypoint parameterization as an RKHS: k = A^-1 on n interior waypoints.

    A = K^T K / dt is the finite-difference metric of CHOMP (K: first differences with
    the ends held at zero), so f^T A f approximates the integral of |f'|^2 and A^-1
    approximates the Green's function min(s, t)(1 - max(s, t)). Between waypoints the
    kernel interpolates linearly, so trajectories are piecewise linear.
    """

    n_waypoints: int = 100

    @cached_property
    def times(self) -> np.ndarray:
        """The interior waypoints' times, (n,)."""
        n = self.n_waypoints
        return np.arange(1, n + 1) / (n + 1)

    @cached_property
    def metric(self) -> np.ndarray:
        """CHOMP's A (n, n)."""
        n, dt = self.n_waypoints, 1.0 / (self.n_waypoints + 1)
        K = np.eye(n + 1, n) - np.eye(n + 1, n, -1)
        return K.T @ K / dt

    @cached_property
    def inverse(self) -> np.ndarray:
        """A^-1 (n, n): the kernel on the waypoints."""
        return np.linalg.inv(self.metric)

    @cached_property
    def _padded_inverse(self) -> np.ndarray:
        """A^-1 with a zero row and column for each fixed end: (n + 2, n + 2)."""
        n = self.n_waypoints
        G = np.zeros((n + 2, n + 2))
        G[1:-1, 1:-1] = self.inverse
        return G

    def apply(self, s, t, A: np.ndarray, ds: int = 0, dt: int = 0) -> np.ndarray:
        """W(s) A^-1 (W(t)^T A): the coefficients spread onto the waypoints, through
        A^-1, interpolated at s; (n^2 D) work however many times s and t hold."""
        s, t = as_grid(s, t)
        A = as_rows(A, t)
        V = self._padded_inverse @ _waypoint_spread(t, A, self.n_waypoints, dt)
        return _waypoint_interpolate(s, V, self.n_waypoints, ds)

    def _gram(self, s, t, ds, dt) -> np.ndarray:
        """W(s) A^-1 W(t)^T for the interpolation weights W: a bilinear interpolation of
        the padded A^-1 (each row of W has two entries)."""
        i, a0, a1 = _waypoint_nodes(s, self.n_waypoints, ds)
        j, b0, b1 = _waypoint_nodes(t, self.n_waypoints, dt)
        G = self._padded_inverse
        rows = a0[:, None] * G[i] + a1[:, None] * G[i + 1]  # (len(s), n + 2)
        return rows[:, j] * b0 + rows[:, j + 1] * b1

    def diag(self, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        """The same bilinear interpolation, at (t_i, t_i) only."""
        t = as_times(t)
        i, a0, a1 = _waypoint_nodes(t, self.n_waypoints, ds)
        _, b0, b1 = _waypoint_nodes(t, self.n_waypoints, dt)
        G = self._padded_inverse
        near = a0 * G[i, i] + a1 * G[i + 1, i]
        far = a0 * G[i, i + 1] + a1 * G[i + 1, i + 1]
        return near * b0 + far * b1


@njit(cache=True)
def _waypoint_nodes(t, n, order):
    """For each time (clipped to [0, 1]), the waypoint at or before it on the grid of n
    interior waypoints with the fixed ends (index 0 and n + 1), and the linear-interpolation
    weights (or their time derivative) of it and the next."""
    i = np.empty(t.size, dtype=np.int64)
    w0, w1 = np.empty(t.size), np.empty(t.size)
    for k in range(t.size):
        x = min(max(t[k], 0.0), 1.0) * (n + 1)
        i[k] = min(int(math.floor(x)), n)
        if order == 0:
            frac = x - i[k]
            w0[k], w1[k] = 1.0 - frac, frac
        elif order == 1:
            w0[k], w1[k] = -(n + 1.0), n + 1.0
        else:
            w0[k], w1[k] = 0.0, 0.0
    return i, w0, w1


@njit(cache=True)
def _waypoint_spread(t, A, n, order):
    """W(t)^T A (or its order-th time derivative's): each coefficient split onto the two
    waypoints around its time."""
    i, a0, a1 = _waypoint_nodes(t, n, order)
    out = np.zeros((n + 2, A.shape[1]))
    scatter_add(out, i, a0.reshape(-1, 1) * A)
    scatter_add(out, i + 1, a1.reshape(-1, 1) * A)
    return out


@njit(cache=True)
def _waypoint_interpolate(s, V, n, ds):
    """W(s) V, or its ds-th time derivative: linear interpolation between waypoints."""
    j, b0, b1 = _waypoint_nodes(s, n, ds)
    out = np.empty((s.size, V.shape[1]))
    for k in range(s.size):
        for d in range(V.shape[1]):
            out[k, d] = b0[k] * V[j[k], d] + b1[k] * V[j[k] + 1, d]
    return out
