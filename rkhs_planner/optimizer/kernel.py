"""The matrix-valued kernel a problem's trajectories live in, as the options name it."""

from __future__ import annotations

import numpy as np

from ..kernels import (
    CubicBSpline,
    GaussianRBF,
    LaplacianRBF,
    MatrixKernel,
    WaypointMetric,
    correlation,
)
from ..problem import Problem
from .options import PlannerOptions


def make_kernel(problem: Problem, options: PlannerOptions) -> MatrixKernel:
    """The matrix-valued kernel k(t, t') B (Gaussian by default).

    With coupling "inertia", B = (1 - s) I + s corr(M(q_start)^-1): the correlation matrix
    of the inverse joint-space inertia (unit diagonal), shrunk towards I by the coupling
    strength s. An avoidance step on one joint then drags the joints it is dynamically
    coupled to, as the kinetic-energy metric would, while each joint keeps the step size
    it has with B = I. Unscaled, M^-1 would let the light wrist joints carry almost every
    step; at full strength, near-parallel axes (joints 1 and 3 at the home pose, -0.97)
    make B nearly singular and cancel steps. s = 0.5 planned the counter-top problems in
    the fewest iterations (scripts/bench_countertop.py).
    """
    dof = problem.robot.dof
    if options.coupling == "identity":
        B = np.eye(dof)
    else:
        s = options.coupling_strength
        C = correlation(np.linalg.inv(problem.robot.inertia(problem.start)))
        B = (1.0 - s) * np.eye(dof) + s * C
    scalar = {
        "gaussian": lambda: GaussianRBF(options.width),
        "laplacian": lambda: LaplacianRBF(options.width),
        "bspline": lambda: CubicBSpline(options.n_basis),
        "waypoints": lambda: WaypointMetric(options.n_waypoints),
    }[options.kernel]()
    return MatrixKernel.separable(scalar, B)
