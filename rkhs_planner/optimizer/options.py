"""The settings of one optimization (`PlannerOptions`), flat but grouped by what they steer.

The dataclass stays flat so that `PlannerOptions(width=...)` and
`dataclasses.replace(options, step=...)` name any setting directly; its fields come in
five groups, marked in the class: the kernel (the trajectory space), the step, the cost,
sampling and joint limits, and stopping with the validation schedule.

Unless a comment says otherwise, a default was tuned on the counter-top problems
(`scripts/bench_countertop.py`: fewest iterations to a certified plan) and is used
unchanged on the MotionBenchMaker sample (`scripts/bench_mbm.py`, `docs/mbm/summary.md`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import PlanningInputError, check_field_types

# the choices of the string-valued settings
KERNELS = ("gaussian", "laplacian", "bspline", "waypoints")
COSTS = ("max", "quadrature", "integral")
BODY_POINTS = ("max", "all")
COUPLINGS = ("inertia", "identity")


@dataclass(frozen=True)
class PlannerOptions:
    """Settings of the RKHS planner (groups: see the module docstring); defaults are tuned
    on the counter-top problems."""

    # --- kernel: the trajectory space
    kernel: str = "gaussian"  # scalar kernel: gaussian, laplacian, bspline or waypoints
    # width of the Gaussian and Laplacian kernels (normalized time): narrower bends more
    # sharply round obstacles but needs more support points for the same path
    width: float = 0.1
    # basis size of the B-spline kernel: more bends more freely, costs a larger basis per
    # step; not tuned (docs/paper/kernels.md)
    n_basis: int = 12
    # grid of the waypoint (CHOMP) kernel and of the integral cost: finer resolves tighter
    # passages, costs a larger Gram matrix per step
    n_waypoints: int = 100
    coupling: str = "inertia"  # joint coupling B: "inertia" (M(q0)^-1) or "identity"
    # B = (1 - s) I + s corr(M^-1); 0.5: fewest iterations on the counter-top problems
    # (see `make_kernel`), 1 makes B nearly singular near parallel axes
    coupling_strength: float = 0.5

    # --- step: f <- (1 - beta/lambda) f - (1/lambda) gradient
    step: float = 8.0  # lambda (dimensionless): larger is a smaller, steadier step
    # weight of the RKHS norm (dimensionless, below step): larger pulls harder towards the
    # prior, the straight line
    beta: float = 0.5

    # --- cost: what the gradient descends
    cost: str = "max"  # reduce: max (N_x sections), quadrature (Gauss-Legendre) or integral
    # N_x: max-violation points per iteration; more push more obstacles per step, each step
    # costs more
    n_sections: int = 8
    # Gauss-Legendre points of the quadrature cost: more integrate more exactly, cost more
    # per step
    n_quadrature: int = 20
    body_points: str = "max"  # at each max time: the max body point ("max") or all in cost
    # epsilon of the hinge (m): wider keeps farther from obstacles, closes narrow passages
    margin: float = 0.04
    # the margin ramps to 0 over this much normalized time near start and goal, which may
    # lie closer to an obstacle than the margin: longer holds a thinner margin over more of
    # the motion
    endpoint_ramp: float = 0.15

    # --- sampling and limits: where costs and joint limits are evaluated
    # time samples per iteration, at least: more resolve the cost more finely, cost more
    # kinematics per iteration
    min_samples: int = 48
    # and no joint moves more than this between samples (rad): finer misses fewer thin
    # obstacles between samples, costs more kinematics per iteration
    sample_step: float = 0.05
    # joint limits are enforced this far inside (rad): larger keeps farther from the
    # limits, narrows the joint box the path may use
    limit_margin: float = 1e-3

    # --- stopping and the validation schedule
    # of one run: more gives a hard problem longer before the run fails (the multi-start
    # caps its runs lower: MultiStartOptions.run_iterations)
    max_iterations: int = 200
    # also check the meshes when the spheres (which over-cover them) penetrate less than
    # this (m): larger calls the costly mesh check sooner on a still-colliding path
    validate_slack: float = 0.01
    # ... from this iteration on (before, spheres must clear): earlier calls the mesh check
    # sooner on a still-colliding path
    slack_after: int = 10
    # and then every this many iterations: more runs fewer mesh checks but finds a clear
    # path later. Both measured against slack_after 5 and validate_every 2, every 3rd
    # sample problem side by side (`scripts/compare_checkouts.py --every 3`), the tuning
    # classes deciding: slack_after 5 took 0.991 of the time per problem at the median
    # there (sum 5.8 -> 7.1 s), 0.876 on the checking classes (5.0 -> 3.9 s);
    # validate_every 2 0.999 (4.9 -> 5.4 s) and 0.964 (4.6 -> 3.3 s). Neither gains on the
    # tuning classes; 10 and 3 stay.
    validate_every: int = 3
    stop_when_clear: bool = True  # False: run max_iterations, validate once (experiments)

    def __post_init__(self):
        check_field_types(self)
        checks = {
            "width": self.width >= 1e-4,  # narrower Gaussians underflow between samples
            "step": self.step > 0,
            "beta": 0 <= self.beta < self.step,
            "n_sections": self.n_sections >= 1,
            "n_basis": self.n_basis >= 4,
            "n_waypoints": self.n_waypoints >= 2,
            "n_quadrature": self.n_quadrature >= 1,
            "min_samples": self.min_samples >= 2,
            "sample_step": self.sample_step > 0,
            "margin": self.margin > 0,
            "validate_slack": self.validate_slack >= 0,
            "validate_every": self.validate_every >= 1,
            "slack_after": self.slack_after >= 0,
            "endpoint_ramp": 0 <= self.endpoint_ramp < 0.5,
            "limit_margin": self.limit_margin >= 0,
            "coupling_strength": 0 <= self.coupling_strength <= 1,
            "max_iterations": self.max_iterations >= 0,
        }
        bad = [k for k, ok in checks.items() if not ok or not np.isfinite(getattr(self, k))]
        if bad:
            values = ", ".join(f"{k}={getattr(self, k):.6g}" for k in bad)
            why = " (need 0 <= beta < step)" if "beta" in bad else ""
            raise PlanningInputError(f"impossible planner settings: {values}{why}")
        choices = {
            "kernel": KERNELS,
            "cost": COSTS,
            "body_points": BODY_POINTS,
            "coupling": COUPLINGS,
        }
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise PlanningInputError(
                    f"unknown {name} {getattr(self, name)!r} (choose from {', '.join(allowed)})"
                )
