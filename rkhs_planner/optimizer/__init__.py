"""Functional gradient descent in a vector-valued RKHS with start, goal and joint-limit
constraints.

Each iteration evaluates the body spheres at a grid of times, takes the max-cost
(time, body point) pair of each of N_x sections, and steps

    f <- (1 - beta/lambda) f - (1/lambda) sum_j K(., t_j) J_j^T grad c_j

followed by the minimum-RKHS-norm correction that restores f(0) = f(1) = 0 and pushes
joint-limit violations back to the limits (the KKT solution of the appendix).

Modules: `options` (PlannerOptions), `kernel` (the kernel the options name),
`constraints` (the projection onto start, goal and limits), `planner` (Planner, its
runs' iterations, `plan`), `run` (the run and evaluation records), `witnesses` and
`goal_set` (extra terms and steps of an iteration), `chomp` (CHOMP's settings), `clock`
(phase timings, deadlines).
"""

from .chomp import chomp_options
from .clock import PhaseClock, deadline_after
from .constraints import (
    LimitTargets,
    constrain,
    correction_weights,
    limit_targets,
    project,
    project_all,
)
from .kernel import make_kernel
from .options import KERNELS, PlannerOptions
from .planner import Planner, plan
from .run import Evaluation, Run

__all__ = [
    "KERNELS",
    "Evaluation",
    "LimitTargets",
    "PhaseClock",
    "Planner",
    "PlannerOptions",
    "Run",
    "chomp_options",
    "constrain",
    "deadline_after",
    "limit_targets",
    "make_kernel",
    "plan",
    "correction_weights",
    "project",
    "project_all",
]
