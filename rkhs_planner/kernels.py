"""Kernels on time: scalar kernels k(s, t) and matrix-valued kernels K(s, t) = sum_m k_m(s, t) B_m.

Scalar kernels follow scikit-learn's habit: one small object, evaluated on arrays in one
call, `k(S, T)` -> Gram matrix (len(S), len(T)), with time derivatives on either argument.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import hermite_e


class Kernel:
    """A scalar positive-definite kernel on [0, 1]."""

    def __call__(self, s, t, ds: int = 0, dt: int = 0) -> np.ndarray:
        """Gram matrix of d^ds/ds^ds d^dt/dt^dt k(s, t) for arrays s and t."""
        raise NotImplementedError

    def diag(self, t) -> np.ndarray:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        return np.array([self(x, x)[0, 0] for x in t])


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

    def diag(self, t) -> np.ndarray:
        return np.ones(np.atleast_1d(t).shape)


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
        return sum(k(s, t, ds) @ A @ B for k, B in self.terms)
