"""Kernels on time: scalar kernels k(s, t) and matrix-valued kernels K(s, t) = sum_m k_m(s, t) B_m.

Scalar kernels follow scikit-learn's habit: one small object, evaluated on arrays in one
call, `k(S, T)` -> Gram matrix (len(S), len(T)), with time derivatives on either argument.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from math import comb

import numpy as np
from numba import njit
from numpy.polynomial import hermite_e
from scipy.interpolate import BSpline

from .arrays import scatter_add

VECTOR_APPLY = 2048  # products (rows x support) from which the Gaussian applies via numpy


class Kernel:
    """A scalar positive-definite kernel on [0, 1]."""

    def __call__(self, s, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        """Gram matrix of d^ds/ds^ds d^dt/dt^dt k(s, t) for arrays s and t."""
        raise NotImplementedError

    def apply(self, s, t, A: np.ndarray, ds: int = 0) -> np.ndarray:
        """sum_j d^ds/ds^ds k(s_i, t_j) A_j for rows A (len(t), D): (len(s), D). Kernels
        with structure (`WaypointMetric`) do this without the Gram matrix."""
        return self(s, t, ds) @ A

    def diag(self, t) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.array([self(x, x)[0, 0] for x in t])

    def __add__(self, other: Kernel) -> Kernel:
        return Sum(self, other)

    def __mul__(self, other: Kernel) -> Kernel:
        return Product(self, other)


@dataclass(frozen=True)
class GaussianRBF(Kernel):
    """k(s, t) = exp(-(s - t)^2 / (2 width^2)) (the paper prints the exponent's sign wrong)."""

    width: float = 0.12

    def __post_init__(self):
        if not np.isfinite(self.width) or self.width <= 0:
            raise ValueError(f"kernel width must be positive, got {self.width}")

    def __call__(self, s, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        u = np.subtract.outer(np.atleast_1d(s).astype(float), np.atleast_1d(t).astype(float))
        x = u / self.width
        k = np.exp(-0.5 * x * x)
        n = ds + dt
        if n == 0:
            return k
        # d^n/du^n exp(-x^2/2) = (-1/w)^n He_n(x) exp(-x^2/2), and d/dt = -d/du.
        coef = np.zeros(n + 1)
        coef[n] = 1.0
        return (-1.0) ** dt * (-1.0 / self.width) ** n * hermite_e.hermeval(x, coef) * k

    def apply(self, s, t, A: np.ndarray, ds: int = 0) -> np.ndarray:
        """sum_j d^ds/ds^ds k(s_i, t_j) A_j for ds <= 2 (higher orders through the Gram
        matrix): small products in one compiled pass, whose calls cost a microsecond
        where numpy's cost several; large ones through numpy, whose vectorized exp is
        twice as fast as the compiled scalar one."""
        if ds > 2:
            return super().apply(s, t, A, ds)
        s, t = _grid(s, t)
        A = np.ascontiguousarray(A, dtype=float).reshape(t.size, -1)
        if s.size * t.size < VECTOR_APPLY:
            return _gaussian_apply(s, t, A, float(self.width), int(ds))
        x = np.subtract.outer(s, t) / self.width
        k = np.exp(-0.5 * x * x)
        if ds:
            k *= (-1.0 / self.width) ** ds * (x if ds == 1 else x * x - 1.0)
        return k @ A

    def diag(self, t) -> np.ndarray:
        return np.ones(np.atleast_1d(t).shape)


@njit(cache=True)
def _gaussian_apply(s, t, A, width, ds):
    """sum_j d^ds/ds^ds exp(-x^2 / 2) A_j, x = (s_i - t_j) / width: the derivative is
    (-1/width)^ds He_ds(x) exp(-x^2 / 2) with He_0 = 1, He_1 = x, He_2 = x^2 - 1."""
    out = np.zeros((s.size, A.shape[1]))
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
    return out


def _grid(s, t) -> tuple[np.ndarray, np.ndarray]:
    return np.atleast_1d(np.asarray(s, dtype=float)), np.atleast_1d(np.asarray(t, dtype=float))


@dataclass(frozen=True)
class LaplacianRBF(Kernel):
    """k(s, t) = exp(-|s - t| / width): continuous but not differentiable on the diagonal
    (derivatives there are taken as 0, the mean of the one-sided ones)."""

    width: float = 0.12

    def __post_init__(self):
        if not np.isfinite(self.width) or self.width <= 0:
            raise ValueError(f"kernel width must be positive, got {self.width}")

    def __call__(self, s, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        if ds and dt:
            raise ValueError(
                "the Laplacian kernel's mixed derivative d2k/dsdt holds a Dirac term at s = t "
                "(2 / width times delta(s - t)), so it is not a kernel function: "
                "Derivative(LaplacianRBF) is refused"
            )
        s, t = _grid(s, t)
        u = np.subtract.outer(s, t)
        k = np.exp(-np.abs(u) / self.width)
        if ds + dt == 0:
            return k
        sign = np.sign(u) / self.width
        return (-sign) ** ds * sign**dt * k

    def diag(self, t) -> np.ndarray:
        return np.ones(np.atleast_1d(t).shape)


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
        interior = np.linspace(0.0, 1.0, self.n_basis - 2)
        knots = np.concatenate([[0.0] * 3, interior, [1.0] * 3])
        return BSpline(knots, np.eye(self.n_basis), 3, extrapolate=False)

    def features(self, t, order: int = 0) -> np.ndarray:
        """(len(t), n_basis) values of the basis functions or their derivatives."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, 1.0)
        spline = self.basis.derivative(order) if order else self.basis
        return np.nan_to_num(spline(t))

    def __call__(self, s, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        return self.features(s, ds) @ self.features(t, dt).T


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
        return np.linalg.inv(self.metric)

    @cached_property
    def _padded_inverse(self) -> np.ndarray:
        """A^-1 with a zero row and column for each fixed end: (n + 2, n + 2)."""
        n = self.n_waypoints
        G = np.zeros((n + 2, n + 2))
        G[1:-1, 1:-1] = self.inverse
        return G

    def _nodes(self, t, order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For each time, the waypoint (index into the padded ends-included grid) at or
        before it and the linear-interpolation weights (or their time derivative) of it
        and the next."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return _waypoint_nodes(t, self.n_waypoints, order)

    def apply(self, s, t, A: np.ndarray, ds: int = 0) -> np.ndarray:
        """W(s) A^-1 (W(t)^T A): the coefficients spread onto the waypoints, through
        A^-1, interpolated at s; (n^2 D) work however many times s and t hold."""
        s, t = _grid(s, t)
        A = np.ascontiguousarray(A, dtype=float).reshape(t.size, -1)
        V = self._padded_inverse @ _waypoint_spread(t, A, self.n_waypoints)
        return _waypoint_interpolate(s, V, self.n_waypoints, ds)

    def __call__(self, s, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        """W(s) A^-1 W(t)^T for the interpolation weights W: a bilinear interpolation of
        the padded A^-1 (each row of W has two entries)."""
        i, a0, a1 = self._nodes(s, ds)
        j, b0, b1 = self._nodes(t, dt)
        G = self._padded_inverse
        near, far = G[i], G[i + 1]  # (len(s), n + 2)
        rows = a0[:, None] * near + a1[:, None] * far
        return rows[:, j] * b0 + rows[:, j + 1] * b1


@njit(cache=True)
def _waypoint_nodes(t, n, order):
    """`WaypointMetric._nodes`: t clipped to [0, 1], on the grid of n interior waypoints."""
    i = np.empty(t.size, dtype=np.int64)
    w0, w1 = np.empty(t.size), np.empty(t.size)
    for k in range(t.size):
        x = min(max(t[k], 0.0), 1.0) * (n + 1)  # 0 and n + 1 are the fixed ends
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
def _waypoint_spread(t, A, n):
    """W(t)^T A: each coefficient split onto the two waypoints around its time."""
    i, a0, a1 = _waypoint_nodes(t, n, 0)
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


@dataclass(frozen=True)
class Derivative(Kernel):
    """k^a(s, t) = d^a/ds^a d^a/dt^a k(s, t): the RKHS whose norm is that of the a-th
    derivative (the derivative reproducing property)."""

    base: Kernel
    order: int = 1

    def __post_init__(self):
        if isinstance(self.base, LaplacianRBF) and self.order > 0:
            self.base(0.0, 0.0, 1, 1)  # raises: its mixed derivative is not a function

    def __call__(self, s, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        return self.base(s, t, ds + self.order, dt + self.order)


@dataclass(frozen=True)
class Sum(Kernel):
    """k1 + k2."""

    k1: Kernel
    k2: Kernel

    def __call__(self, s, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        return self.k1(s, t, ds, dt) + self.k2(s, t, ds, dt)


@dataclass(frozen=True)
class Product(Kernel):
    """k1 * k2, with derivatives by the Leibniz rule."""

    k1: Kernel
    k2: Kernel

    def __call__(self, s, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        total = 0.0
        for i in range(ds + 1):
            for j in range(dt + 1):
                w = comb(ds, i) * comb(dt, j)
                total = total + w * self.k1(s, t, i, j) * self.k2(s, t, ds - i, dt - j)
        return total


def correlation(B: np.ndarray) -> np.ndarray:
    """Symmetrize a joint-coupling matrix and scale it to unit diagonal: D^-1/2 B D^-1/2.

    This keeps how joints move together and drops how much each moves alone.
    """
    B = np.asarray(B, dtype=float)
    B = 0.5 * (B + B.T)
    s = 1.0 / np.sqrt(np.diag(B))
    return B * s[:, None] * s[None, :]


@dataclass(frozen=True)
class MatrixKernel:
    """K(s, t) = sum_m k_m(s, t) B_m: a sum of separable terms, each B_m symmetric PSD (D x D).

    A single term with B = I is D independent copies of k; with B from the arm's inertia
    it couples the joints.
    """

    terms: tuple[tuple[Kernel, np.ndarray], ...]

    @classmethod
    def separable(cls, k: Kernel, B: np.ndarray) -> MatrixKernel:
        return cls(((k, np.asarray(B, dtype=float)),))

    @property
    def dim(self) -> int:
        return self.terms[0][1].shape[0]

    def __add__(self, other: MatrixKernel) -> MatrixKernel:
        return MatrixKernel(self.terms + other.terms)

    def block(self, s, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        """K(s_i, t_j) as an array (len(s), len(t), D, D)."""
        return sum(np.multiply.outer(k(s, t, ds, dt), B) for k, B in self.terms)

    def gram(self, s, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        """The block Gram matrix (len(s) D, len(t) D), row (i, d), column (j, e)."""
        G = self.block(s, t, ds, dt)
        n, m, D, _ = G.shape
        return G.transpose(0, 2, 1, 3).reshape(n * D, m * D)

    def apply(self, s, t, A: np.ndarray, ds: int = 0) -> np.ndarray:
        """sum_j K(s_i, t_j) a_j for coefficients A (len(t), D): an array (len(s), D)."""
        return sum(k.apply(s, t, A, ds) @ B for k, B in self.terms)
