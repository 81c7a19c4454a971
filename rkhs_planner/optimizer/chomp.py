"""CHOMP's settings in this optimizer's terms (the baseline of the paper's comparisons)."""

from __future__ import annotations

from .options import PlannerOptions


def chomp_options(eta: float = 1000.0, smoothness: float = 25.0, **changes) -> PlannerOptions:
    """CHOMP as an instance of the same optimizer: the waypoint kernel A^-1 on
    `n_waypoints` waypoints (the covariant update), CHOMP's integral cost over all
    waypoints, joints uncoupled.

    `eta` and `smoothness` (lambda_s) are in CHOMP's own units: the paper ran CHOMP with
    eta = 200 on its 7-DOF arm; on our counter-top problems eta = 200 oscillates and leaves
    the joint limits, eta = 1000 solves them, hence the default; how smoothness = 25 was
    chosen is not recorded. There A = K^T K and the obstacle gradient is not weighted by
    dt. With the RKHS normalization used here (A / dt, dt-weighted gradients) they become
    step = eta dt^2 and beta = smoothness dt^2, and the update
    xi <- (1 - lambda_s/eta) xi - (1/eta) A^-1 grad U_obs is CHOMP's exactly.
    """
    n = changes.get("n_waypoints", PlannerOptions.n_waypoints)
    dt2 = 1.0 / (n + 1) ** 2
    settings = dict(
        kernel="waypoints",
        cost="integral",
        coupling="identity",
        step=eta * dt2,
        beta=smoothness * dt2,
    )
    settings.update(changes)
    return PlannerOptions(**settings)
