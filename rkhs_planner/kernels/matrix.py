"""Matrix-valued kernels K(s, t) = sum_m k_m(s, t) B_m over D joints."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.linalg import LinAlgError, cho_factor, cho_solve

from ..settings import GRAM_PIVOT_RATIO
from .radial import GaussianRBF
from .scalar import Kernel


def correlation(B: np.ndarray) -> np.ndarray:
    """Symmetrize a joint-coupling matrix and scale it to unit diagonal: D^-1/2 B D^-1/2.

    This keeps how joints move together and drops how much each moves alone.
    """
    B = np.asarray(B, dtype=float)
    B = 0.5 * (B + B.T)
    s = 1.0 / np.sqrt(np.diag(B))
    return B * s[:, None] * s[None, :]


def solve_gram(G: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """G^-1 rhs for a Gram matrix G (of constraints, or of a kernel at a few times): by
    Cholesky where its pivots show G well conditioned (their squared ratio below
    GRAM_PIVOT_RATIO), else by least squares (SVD, the minimum-norm answer where G is
    singular, as when two constraints nearly coincide). On one BLAS thread a Cholesky
    solve of 35 constraints takes 36 us, the least-squares one 405 us; where both apply,
    they agree to rounding."""
    try:
        factor = cho_factor(G, lower=True, check_finite=False)
    except LinAlgError:
        return np.linalg.lstsq(G, rhs, rcond=None)[0]
    pivots = np.abs(np.diag(factor[0]))
    if pivots.min() > 0.0 and (pivots.max() / pivots.min()) ** 2 < GRAM_PIVOT_RATIO:
        return cho_solve(factor, rhs, check_finite=False)
    return np.linalg.lstsq(G, rhs, rcond=None)[0]


@dataclass(frozen=True)
class MatrixKernel:
    """K(s, t) = sum_m k_m(s, t) B_m: a sum of separable terms, each B_m symmetric PSD (D x D).

    A single term with B = I is D independent copies of k; with B from the arm's inertia
    it couples the joints. `K(S, T)` is the block Gram matrix, like a scalar kernel's Gram;
    `scalar` and `coupling` are the k and B of a single term (`separable`).
    """

    terms: tuple[tuple[Kernel, np.ndarray], ...]

    @classmethod
    def separable(cls, k: Kernel, B: np.ndarray) -> MatrixKernel:
        """K(s, t) = k(s, t) B."""
        return cls(((k, np.asarray(B, dtype=float)),))

    @property
    def dim(self) -> int:
        """D, the dimension of the trajectories."""
        return self.terms[0][1].shape[0]

    @property
    def scalar(self) -> Kernel:
        """The scalar kernel k of a single-term kernel k B (ValueError for a sum of
        terms: read those from `terms`)."""
        return self._single()[0]

    @property
    def coupling(self) -> np.ndarray:
        """The joint coupling B of a single-term kernel k B (ValueError for a sum)."""
        return self._single()[1]

    @cached_property
    def ends_inverse(self) -> np.ndarray:
        """(2 D, 2 D) the (pseudo-)inverse of K at times 0 and 1 (read-only), computed once
        per kernel: it maps a residual at a trajectory's ends to the kernel terms there that
        remove it (`constraints.meet_ends`). By Cholesky where that Gram matrix is well
        conditioned (`solve_gram`; a Gaussian of width 0.1 has its two ends' terms nearly
        apart), else the minimum-norm least squares that the pseudo-inverse gives."""
        G = self(np.array([0.0, 1.0]))
        inverse = solve_gram(G, np.eye(G.shape[0]))
        inverse.flags.writeable = False
        return inverse

    @cached_property
    def gaussian_width(self) -> float | None:
        """The width of a single-term Gaussian kernel k B (the planner's default), None for
        any other: trajectories in it evaluate in one compiled pass
        (`radial.line_plus_gaussian`)."""
        if len(self.terms) == 1 and type(self.terms[0][0]) is GaussianRBF:
            return float(self.terms[0][0].width)
        return None

    def _single(self) -> tuple[Kernel, np.ndarray]:
        if len(self.terms) != 1:
            raise ValueError(f"this matrix kernel sums {len(self.terms)} terms; see `terms`")
        return self.terms[0]

    def __add__(self, other: MatrixKernel) -> MatrixKernel:
        return MatrixKernel(self.terms + other.terms)

    def block(self, s, t=None, ds: int = 0, dt: int = 0) -> np.ndarray:
        """K(s_i, t_j) as an array (len(s), len(t), D, D); t None: t = s."""
        return sum(np.multiply.outer(k(s, t, ds, dt), B) for k, B in self.terms)

    def __call__(self, s, t=None, ds: int = 0, dt: int = 0) -> np.ndarray:
        """The block Gram matrix (len(s) D, len(t) D), row (i, d), column (j, e); t None:
        of s with itself."""
        G = self.block(s, t, ds, dt)
        n, m, D, _ = G.shape
        return G.transpose(0, 2, 1, 3).reshape(n * D, m * D)

    gram = __call__

    def diag(self, t) -> np.ndarray:
        """The block Gram matrix's diagonal K(t_i, t_i)[d, d], (len(t) D,) in its row order."""
        return sum(np.multiply.outer(k.diag(t), np.diag(B)) for k, B in self.terms).reshape(-1)

    def entries(self, s, i, t=None, j=None) -> np.ndarray:
        """K(s_a, t_b)[i_a, j_b] for times s with joints i (and t with j; None: s and i):
        the Gram matrix of the joint evaluations f -> f_i(s), which constraints solve with."""
        if t is None:
            t, j = s, i
        return sum(k(s, t) * B[np.ix_(i, j)] for k, B in self.terms)

    def apply(self, s, t, A: np.ndarray, ds: int = 0, dt: int = 0) -> np.ndarray:
        """sum_j K(s_i, t_j) a_j for coefficients A (len(t), D): an array (len(s), D)."""
        return sum(k.apply(s, t, A, ds, dt) @ B for k, B in self.terms)
