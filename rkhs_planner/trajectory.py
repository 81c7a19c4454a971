"""Trajectories on normalized time t in [0, 1]: the `Trajectory` protocol every kind
implements, the kernel trajectory xi(t) = seed(t) + sum_i K(t, t_i) a_i of a vector-valued
RKHS, and the piecewise-linear path of a sampling planner."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Protocol, runtime_checkable

import numpy as np

from .arrays import merge_support
from .errors import PlanningInputError
from .kernels import MatrixKernel
from .kernels.radial import gaussian_peak_bound, gaussian_products, line_plus_gaussian
from .settings import SUPPORT_MERGE_TOL as MERGE_TOL
from .settings import VECTOR_APPLY


@runtime_checkable
class Trajectory(Protocol):
    """What the checks, timing, export and drawing need of a trajectory on t in [0, 1]:
    its configurations and time derivatives at an array of times, its two ends and
    uniform samples. `isinstance(x, Trajectory)` tests for these members."""

    start: np.ndarray  # (D,) the configuration at t = 0
    goal: np.ndarray  # (D,) the configuration at t = 1

    def __call__(self, t, order: int = 0) -> np.ndarray:
        """Configurations (order 0) or their order-th time derivative at times t, (len(t), D)."""
        ...

    def sample(self, n: int = 100) -> tuple[np.ndarray, np.ndarray]:
        """n >= 2 uniform times on [0, 1] and the configurations there."""
        ...


@dataclass(frozen=True)
class KernelTrajectory:
    """Straight-line seed from start to goal plus a kernel expansion (a `Trajectory`).

    `times` (n,) are the support times, `coeffs` (n, D) their coefficients. Support points
    at the same time share one coefficient, so the support stays as small as the set of
    distinct times the optimizer touched.
    """

    start: np.ndarray
    goal: np.ndarray
    kernel: MatrixKernel
    times: np.ndarray
    coeffs: np.ndarray

    @classmethod
    def straight(cls, start, goal, kernel: MatrixKernel) -> KernelTrajectory:
        """The straight line from start to goal: the seed alone, no kernel terms yet."""
        start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
        return cls(start, goal, kernel, np.empty(0), np.empty((0, start.size)))

    @property
    def dim(self) -> int:
        """Degrees of freedom of the trajectory."""
        return self.start.size

    @property
    def support_size(self) -> int:
        """Number of kernel centres (times) the expansion holds."""
        return self.times.size

    def seed(self, t, order: int = 0) -> np.ndarray:
        """The straight line's `order`-th time derivative at times t, (len(t), dim)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if order == 0:
            return self.start + np.multiply.outer(t, self.goal - self.start)
        if order == 1:
            return np.broadcast_to(self.goal - self.start, (t.size, self.dim)).copy()
        return np.zeros((t.size, self.dim))

    def deformation(self, t, order: int = 0) -> np.ndarray:
        """f(t) or its time derivatives, (len(t), D)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if self.times.size == 0:
            return np.zeros((t.size, self.dim))
        return self.kernel.apply(t, self.times, self.coeffs, order)

    def __call__(self, t, order: int = 0) -> np.ndarray:
        """xi(t) (order 0), velocity (1) or acceleration (2) for an array of times, (len(t), D)."""
        width = getattr(self.kernel, "gaussian_width", None)  # (a bare line may have none)
        if width is not None and 0 <= order <= 2:  # the optimizer's hot path
            t = np.ascontiguousarray(np.atleast_1d(t), dtype=float)
            if t.size * self.times.size >= VECTOR_APPLY:  # numpy's exp pays from there
                return self.seed(t, order) + gaussian_products(
                    t, self.times, self._coupled, width, order
                )
            return line_plus_gaussian(t, self.start, self.goal, self.times, self._coupled,
                                      width, order)  # fmt: skip
        return self.seed(t, order) + self.deformation(t, order)

    def deformation_bound(self, first: np.ndarray, last: np.ndarray) -> np.ndarray | None:
        """(B, D) bounds on |f_d(t)| for t in each interval [first_b, last_b], without
        evaluating f: sum_i k(t, t_i) |(a_i B)_d| with each Gaussian at its peak over the
        interval (at the point nearest t_i); None unless the kernel is a single Gaussian
        term (k B)."""
        width = getattr(self.kernel, "gaussian_width", None)
        if width is None:
            return None
        first = np.ascontiguousarray(first, dtype=float)
        last = np.ascontiguousarray(last, dtype=float)
        return gaussian_peak_bound(first, last, self.times, self._coupled, width)

    @cached_property
    def _coupled(self) -> np.ndarray:
        """The coefficients through the coupling of a single-term kernel, coeffs @ B."""
        return np.ascontiguousarray(self.coeffs @ self.kernel.coupling)

    def norm2(self) -> float:
        """Squared RKHS norm of the deformation, sum_ij a_i^T K(t_i, t_j) a_j."""
        if self.times.size == 0:
            return 0.0
        G = self.kernel(self.times)
        a = self.coeffs.reshape(-1)
        return float(a @ G @ a)

    def scaled(self, factor: float) -> KernelTrajectory:
        """This trajectory with its kernel expansion scaled by `factor` (the line is kept)."""
        return KernelTrajectory(
            self.start, self.goal, self.kernel, self.times, factor * self.coeffs
        )

    def joint_scaled(self, factors) -> KernelTrajectory:
        """This trajectory with joint d of its deformation scaled by factors[d] (the line is
        kept): f_d -> r_d f_d, the coupled coefficients (a_i B) scaled column by column."""
        coupled = self._coupled * np.asarray(factors, dtype=float)
        coeffs = np.linalg.solve(self.kernel.coupling, coupled.T).T  # B is symmetric
        return KernelTrajectory(self.start, self.goal, self.kernel, self.times, coeffs)

    def added(self, times, coeffs) -> KernelTrajectory:
        """This trajectory plus sum_j K(., t_j) c_j, merging support times that coincide."""
        times = np.atleast_1d(np.asarray(times, dtype=float))
        coeffs = np.asarray(coeffs, dtype=float).reshape(times.size, self.dim)
        if not (self.times.size + times.size):
            return self
        merged_t, merged_c = merge_support(
            self.times, np.ascontiguousarray(self.coeffs), times, np.ascontiguousarray(coeffs),
            MERGE_TOL,
        )  # fmt: skip
        return KernelTrajectory(self.start, self.goal, self.kernel, merged_t, merged_c)

    def sample(self, n: int = 100) -> tuple[np.ndarray, np.ndarray]:
        """n uniform times on [0, 1] and the configurations there (n >= 2)."""
        return uniform_samples(self, n)

    def freeze(self) -> None:
        """Give it read-only copies of its arrays: a certified trajectory stays the one
        certified, and the arrays it shared (the problem's start and goal, a seed's support)
        stay writable for their owners. (Flagging the shared ones read-only made the
        problem's start read-only halfway through a plan, so numba compiled its kernels
        again, once per process, for that mix of flags.)"""
        for name in ("start", "goal", "times", "coeffs"):
            array = np.array(getattr(self, name))
            array.flags.writeable = False
            object.__setattr__(self, name, array)


class PolylineTrajectory:
    """A piecewise-linear path on [0, 1], timed by cumulative joint-space length (a
    `Trajectory`).

    Same attributes as KernelTrajectory: `times` are the vertex times and `coeffs` the
    vertices (the coefficients of the piecewise-linear hat basis).
    """

    def __init__(self, waypoints: np.ndarray):
        W = np.atleast_2d(np.asarray(waypoints, dtype=float))
        if len(W) < 2:
            W = np.vstack([W, W])
        self.coeffs = W
        self.times = arc_times(W)
        self.start = W[0].copy()
        self.goal = W[-1].copy()

    @property
    def dim(self) -> int:
        """D, the number of joints."""
        return self.coeffs.shape[1]

    @property
    def support_size(self) -> int:
        """The number of vertices."""
        return self.times.size

    def __call__(self, t, order: int = 0) -> np.ndarray:
        """Positions (order 0) or the piecewise-constant velocity (1); zero beyond."""
        t = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, 1.0)
        W, s = self.coeffs, self.times
        if order == 0:
            return np.stack([np.interp(t, s, W[:, j]) for j in range(self.dim)], axis=1)
        if order == 1:
            dt = np.diff(s)
            slope = np.diff(W, axis=0) / np.where(dt > 0, dt, 1.0)[:, None]
            k = np.clip(np.searchsorted(s, t, side="right") - 1, 0, len(dt) - 1)
            return slope[k]
        return np.zeros((t.size, self.dim))

    def sample(self, n: int = 100) -> tuple[np.ndarray, np.ndarray]:
        """n uniform times on [0, 1] and the configurations there (n >= 2)."""
        return uniform_samples(self, n)


def arc_times(waypoints: np.ndarray) -> np.ndarray:
    """Times on [0, 1] proportional to cumulative joint-space (Euclidean) length."""
    W = np.asarray(waypoints, dtype=float)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(W, axis=0), axis=1))])
    if s[-1] <= 0.0:
        return np.linspace(0.0, 1.0, len(W))
    return s / s[-1]


def uniform_samples(trajectory: Trajectory, n: int) -> tuple[np.ndarray, np.ndarray]:
    """n >= 2 uniform times on [0, 1] and a trajectory's configurations there."""
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
        raise PlanningInputError(f"need an integer of at least 2 samples, got {n!r}")
    t = np.linspace(0.0, 1.0, n)
    return t, trajectory(t)


def waypoint_smoothness(Q: np.ndarray) -> float:
    """The common smoothness metric: 1/2 sum ||finite-difference acceleration||^2 dt.

    Q holds uniform samples of a trajectory on [0, 1] (100 of them by convention); the sum
    approximates 1/2 of the integral of |xi''(t)|^2, zero for a straight line.
    """
    Q = np.asarray(Q, dtype=float)
    dt = 1.0 / (len(Q) - 1)
    acc = (Q[2:] - 2.0 * Q[1:-1] + Q[:-2]) / dt**2
    return 0.5 * float(np.sum(acc * acc) * dt)
