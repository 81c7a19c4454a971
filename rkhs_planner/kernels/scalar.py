"""The scalar kernel's interface (scikit-learn's shape), the constant kernel and the
composites: derivative, sum and product kernels."""

from __future__ import annotations

import numbers
from dataclasses import dataclass
from math import comb

import numpy as np


class Kernel:
    """A scalar positive-definite kernel on [0, 1]. Subclasses define `_gram`; those with
    structure also `apply` and `diag`, which otherwise go through the Gram matrix."""

    __array_ufunc__ = None  # `np.float64(2.0) * k` defers to Kernel.__rmul__

    def __call__(self, s, t=None, ds: int = 0, dt: int = 0) -> np.ndarray:
        """Gram matrix (len(s), len(t)) of d^ds/ds^ds d^dt/dt^dt k(s, t) for arrays of
        times s and t; t None: of s with itself."""
        s, t = as_grid(s, s if t is None else t)
        return self._gram(s, t, ds, dt)

    def _gram(self, s: np.ndarray, t: np.ndarray, ds: int, dt: int) -> np.ndarray:
        raise NotImplementedError

    def apply(self, s, t, A: np.ndarray, ds: int = 0, dt: int = 0) -> np.ndarray:
        """sum_j d^ds/ds^ds d^dt/dt^dt k(s_i, t_j) A_j for rows A (len(t), D): (len(s), D)."""
        return self(s, t, ds, dt) @ A

    def diag(self, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        """The Gram matrix's diagonal, d^ds/ds^ds d^dt/dt^dt k(t_i, t_i): (len(t),)."""
        t = as_times(t)
        return np.diagonal(self(t, t, ds, dt)).copy()

    def __add__(self, other: Kernel | float) -> Kernel:
        return Sum(self, _as_kernel(other))

    def __radd__(self, other: float) -> Kernel:
        return Sum(_as_kernel(other), self)

    def __mul__(self, other: Kernel | float) -> Kernel:
        return Product(self, _as_kernel(other))

    def __rmul__(self, other: float) -> Kernel:
        return Product(_as_kernel(other), self)


def _as_kernel(x) -> Kernel:
    """A kernel as it is, a number as the constant kernel."""
    if isinstance(x, Kernel):
        return x
    if isinstance(x, numbers.Real) and not isinstance(x, bool):
        return ConstantKernel(float(x))
    raise TypeError(f"a kernel combines with kernels and numbers, not {type(x).__name__}")


def as_times(t) -> np.ndarray:
    """Times as a 1-D float array."""
    return np.atleast_1d(np.asarray(t, dtype=float))


def as_grid(s, t) -> tuple[np.ndarray, np.ndarray]:
    """Both arguments of a kernel as 1-D float arrays."""
    return as_times(s), as_times(t)


def as_rows(A: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Coefficients as a contiguous (len(t), D) array."""
    return np.ascontiguousarray(A, dtype=float).reshape(t.size, -1)


class Stationary(Kernel):
    """A kernel of s - t alone: its diagonal is the one value k(0, 0), for any derivative."""

    def diag(self, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        return np.full(as_times(t).shape, self(0.0, 0.0, ds, dt)[0, 0])


@dataclass(frozen=True)
class ConstantKernel(Stationary):
    """k(s, t) = value (scikit-learn's ConstantKernel): `c * k` is Product(ConstantKernel(c),
    k), k scaled by c, and `k + c` adds a constant offset. A kernel for value >= 0."""

    value: float = 1.0

    def __post_init__(self):
        if not np.isfinite(self.value) or self.value < 0:
            raise ValueError(f"a constant kernel needs a value >= 0, got {self.value}")

    def _gram(self, s, t, ds, dt) -> np.ndarray:
        return np.full((s.size, t.size), self.value if ds + dt == 0 else 0.0)

    def apply(self, s, t, A: np.ndarray, ds: int = 0, dt: int = 0) -> np.ndarray:
        """value times the coefficients' sum in every row (zero for a derivative)."""
        s, t = as_grid(s, t)
        A = as_rows(A, t)
        total = self.value * A.sum(axis=0) if ds + dt == 0 else np.zeros(A.shape[1])
        return np.broadcast_to(total, (s.size, A.shape[1])).copy()


@dataclass(frozen=True)
class Derivative(Kernel):
    """k^a(s, t) = d^a/ds^a d^a/dt^a k(s, t): the RKHS whose norm is that of the a-th
    derivative (the derivative reproducing property). Refused (ValueError) for a base
    whose mixed derivative is not a function, such as the Laplacian's."""

    base: Kernel
    order: int = 1

    def __post_init__(self):
        if self.order < 0:
            raise ValueError(f"a derivative order must be >= 0, got {self.order}")
        if self.order:
            self.base(0.0, 0.0, self.order, self.order)  # raises where it is not a function

    def _gram(self, s, t, ds, dt) -> np.ndarray:
        return self.base(s, t, ds + self.order, dt + self.order)

    def apply(self, s, t, A: np.ndarray, ds: int = 0, dt: int = 0) -> np.ndarray:
        return self.base.apply(s, t, A, ds + self.order, dt + self.order)

    def diag(self, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        return self.base.diag(t, ds + self.order, dt + self.order)


@dataclass(frozen=True)
class Sum(Kernel):
    """k1 + k2."""

    k1: Kernel
    k2: Kernel

    def _gram(self, s, t, ds, dt) -> np.ndarray:
        return self.k1(s, t, ds, dt) + self.k2(s, t, ds, dt)

    def apply(self, s, t, A: np.ndarray, ds: int = 0, dt: int = 0) -> np.ndarray:
        return self.k1.apply(s, t, A, ds, dt) + self.k2.apply(s, t, A, ds, dt)

    def diag(self, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        return self.k1.diag(t, ds, dt) + self.k2.diag(t, ds, dt)


@dataclass(frozen=True)
class Product(Kernel):
    """k1 * k2, with derivatives by the Leibniz rule; a constant factor only scales."""

    k1: Kernel
    k2: Kernel

    def _leibniz(self, part, ds: int, dt: int):
        """sum over i <= ds, j <= dt of C(ds, i) C(dt, j) part(k1, i, j) part(k2, ds - i,
        dt - j), for part a Gram matrix or a diagonal."""
        total = 0.0
        for i in range(ds + 1):
            for j in range(dt + 1):
                w = comb(ds, i) * comb(dt, j)
                total = total + w * part(self.k1, i, j) * part(self.k2, ds - i, dt - j)
        return total

    def _gram(self, s, t, ds, dt) -> np.ndarray:
        return self._leibniz(lambda k, i, j: k(s, t, i, j), ds, dt)

    def diag(self, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        t = as_times(t)
        return self._leibniz(lambda k, i, j: k.diag(t, i, j), ds, dt)

    def apply(self, s, t, A: np.ndarray, ds: int = 0, dt: int = 0) -> np.ndarray:
        """c k.apply for a constant factor c (k keeps its own structure), else through
        the Gram matrix."""
        if isinstance(self.k1, ConstantKernel):
            return self.k1.value * self.k2.apply(s, t, A, ds, dt)
        if isinstance(self.k2, ConstantKernel):
            return self.k2.value * self.k1.apply(s, t, A, ds, dt)
        return super().apply(s, t, A, ds, dt)
