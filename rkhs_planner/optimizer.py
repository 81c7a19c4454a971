"""Functional gradient descent in a vector-valued RKHS with start, goal and joint-limit constraints.

Each iteration evaluates the body spheres at a grid of times, takes the max-cost
(time, body point) pair of each of N_x sections, and steps

    f <- (1 - beta/lambda) f - (1/lambda) sum_j K(., t_j) J_j^T grad c_j

followed by the minimum-RKHS-norm correction that restores f(0) = f(1) = 0 and pushes
joint-limit violations back to the limits (the KKT solution of the appendix).
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from .cost import WorkspaceCost, chomp_gradient, gauss_legendre, hinge, max_points
from .errors import PlanningInputError, check_field_types
from .kernels import (
    CubicBSpline,
    GaussianRBF,
    LaplacianRBF,
    MatrixKernel,
    WaypointMetric,
    correlation,
)
from .problem import Problem, time_limit_seconds
from .result import PlanResult
from .trajectory import KernelTrajectory, waypoint_smoothness
from .validation import CollisionChecker, ValidationReport

LIMIT_CHECK_SAMPLES = 400
LIMIT_TOL = 1e-10  # below the dense check's tolerance
GOAL_STEP = 0.05  # rad: most a goal-set step moves the end (the pose solver's own step cap)
LIMIT_RAMP = 0.05  # normalized time over which a start or goal on its limit moves off it
WITNESS_MARGIN = 0.005  # hinge width of witness terms from the mesh check (m)
WITNESS_CLEAR = 0.001  # a witness counts as clear past this hull distance (m)
WITNESS_RUNS = 8  # colliding runs the mesh check reports per validation
KERNELS = ("gaussian", "laplacian", "bspline", "waypoints")


@dataclass(frozen=True)
class PlannerOptions:
    """Settings of the RKHS planner; defaults are tuned on the counter-top problems."""

    kernel: str = "gaussian"  # scalar kernel: gaussian, laplacian, bspline or waypoints
    width: float = 0.1  # width of the Gaussian and Laplacian kernels on normalized time
    n_basis: int = 12  # basis size of the B-spline kernel
    n_waypoints: int = 100  # grid of the waypoint (CHOMP) kernel and of the integral cost
    coupling: str = "inertia"  # joint coupling B: "inertia" (M(q0)^-1) or "identity"
    coupling_strength: float = 0.5  # B = (1 - s) I + s corr(M^-1)
    step: float = 8.0  # lambda: larger is a smaller step
    beta: float = 0.5  # weight of the RKHS norm
    cost: str = "max"  # reduce: max (N_x sections), quadrature (Gauss-Legendre) or integral
    n_sections: int = 8  # N_x: max-violation points per iteration
    n_quadrature: int = 20  # Gauss-Legendre points of the quadrature cost
    body_points: str = "max"  # at each max time: the max body point ("max") or all in cost
    min_samples: int = 48  # time samples per iteration, at least
    sample_step: float = 0.05  # and no joint moves more than this between samples (rad)
    margin: float = 0.04  # epsilon of the hinge (m)
    endpoint_ramp: float = 0.15  # margin ramps to 0 over this much time near start and goal
    limit_margin: float = 1e-3  # joint limits are enforced this far inside (rad)
    max_iterations: int = 200
    validate_slack: float = 0.01  # also check the meshes when spheres penetrate less (m)
    slack_after: int = 10  # ... from this iteration on (before, spheres must clear)
    validate_every: int = 3  # and then every this many iterations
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
            "cost": ("max", "quadrature", "integral"),
            "body_points": ("max", "all"),
            "coupling": ("inertia", "identity"),
        }
        for name, allowed in choices.items():
            if getattr(self, name) not in allowed:
                raise PlanningInputError(
                    f"unknown {name} {getattr(self, name)!r} (choose from {', '.join(allowed)})"
                )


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


def project(
    traj: KernelTrajectory, times: np.ndarray, joints: np.ndarray, targets: np.ndarray
) -> KernelTrajectory:
    """Minimum-norm correction sum_c K(., t_c) e_{j_c} mu_c with xi_{j_c}(t_c) = target_c."""
    return project_all(traj, times, joints, np.asarray(targets)[None])[0]


def project_all(
    traj: KernelTrajectory, times: np.ndarray, joints: np.ndarray, targets: np.ndarray
) -> list[KernelTrajectory]:
    """`project` for each row of targets (n, c) at once: the constraints share one Gram
    matrix, so n corrections cost one factorization."""
    c = np.arange(times.size)
    residual = targets - traj(times)[c, joints]
    G = sum(k(times, times) * B[np.ix_(joints, joints)] for k, B in traj.kernel.terms)
    mu = np.linalg.lstsq(G, residual.T, rcond=None)[0]
    out = []
    for m in mu.T:
        coeffs = np.zeros((times.size, traj.dim))
        coeffs[c, joints] = m
        out.append(traj.added(times, coeffs))
    return out


@dataclass(frozen=True)
class LimitTargets:
    """What `constrain` holds a problem's trajectories to, computed once: a fine grid of
    interior times, the joint targets there (the limits less the margin, ramped near a
    start or goal on its limit), how far past them a sample may lie, and the
    minimum-norm solve for the 2 D endpoint equalities (their Gram matrix is fixed)."""

    grid: np.ndarray  # (G,)
    hi: np.ndarray  # (G, D)
    lo: np.ndarray
    tol_hi: np.ndarray
    tol_lo: np.ndarray
    ends: np.ndarray  # (2 D, 2 D) pseudo-inverse of the endpoint Gram matrix


def limit_targets(traj: KernelTrajectory, lower, upper, margin: float) -> LimitTargets:
    """The targets of `constrain` for trajectories with traj's start, goal and kernel."""
    grid = np.linspace(0.0, 1.0, LIMIT_CHECK_SAMPLES)[1:-1]  # the ends are equalities
    hi = upper - margin * _room(grid, upper - traj.start, upper - traj.goal, margin)
    lo = lower + margin * _room(grid, traj.start - lower, traj.goal - lower, margin)
    ends = np.linalg.pinv(traj.kernel.gram(np.array([0.0, 1.0]), np.array([0.0, 1.0])))
    return LimitTargets(
        grid,
        hi,
        lo,
        np.maximum(0.5 * (upper - hi), LIMIT_TOL),
        np.maximum(0.5 * (lo - lower), LIMIT_TOL),
        ends,
    )


def constrain(traj: KernelTrajectory, targets: LimitTargets) -> KernelTrajectory:
    """Restore start and goal exactly and bring joint-limit violations back inside.

    Active set: the worst time of each run of violation per joint is held at its target
    in `targets` (`limit_targets`: the limit less the margin, less only what a start or
    goal closer to its limit leaves, growing to the full margin within LIMIT_RAMP of it)
    together with the 2 D endpoint equalities; repeated until no sample of the targets'
    grid is more than half its margin past its target, or a few rounds have passed.
    """
    D = traj.dim
    grid, hi, lo = targets.grid, targets.hi, targets.lo
    tol_hi, tol_lo = targets.tol_hi, targets.tol_lo
    t_act = np.repeat([0.0, 1.0], D)
    j_act = np.tile(np.arange(D), 2)
    v_act = np.concatenate([traj.start, traj.goal])
    ends = np.array([0.0, 1.0])
    residual = v_act - traj(ends).reshape(-1)
    if np.abs(residual).max() > 0.0:  # a trajectory that meets its ends is left as it is
        traj = traj.added(ends, (targets.ends @ residual).reshape(2, D))
    for round_ in range(8):
        if round_:
            traj = project(traj, t_act, j_act, v_act)
        Q = traj(grid)
        over, under = Q - hi, lo - Q
        viol = np.maximum(over, under)
        bad = (over > tol_hi) | (under > tol_lo)
        if not bad.any():
            break
        new_t, new_j, new_v = [], [], []
        for j in np.flatnonzero(bad.any(axis=0)):
            runs = np.flatnonzero(np.diff(np.concatenate([[0], (viol[:, j] > 0).astype(int), [0]])))
            for a, b in zip(runs[::2], runs[1::2], strict=True):
                if not bad[a:b, j].any():
                    continue
                k = a + int(np.argmax(viol[a:b, j]))
                new_t.append(grid[k])
                new_j.append(j)
                new_v.append(hi[k, j] if over[k, j] > 0 else lo[k, j])
        t_act = np.concatenate([t_act, new_t])
        j_act = np.concatenate([j_act, np.asarray(new_j, dtype=int)])
        v_act = np.concatenate([v_act, new_v])
    return traj


def _room(t: np.ndarray, start_room, goal_room, margin: float) -> np.ndarray:
    """Fraction (len(t), D) of the limit margin kept at times t: what the start and goal
    keep from their limits, growing linearly to all of it within LIMIT_RAMP of them."""
    at_start = np.asarray(start_room) / max(margin, 1e-12) + t[:, None] / LIMIT_RAMP
    at_goal = np.asarray(goal_room) / max(margin, 1e-12) + (1.0 - t[:, None]) / LIMIT_RAMP
    return np.clip(np.minimum(at_start, at_goal), 0.0, 1.0)


class _Clock:
    """Accumulates wall time per named phase."""

    def __init__(self):
        self.total: dict[str, float] = {}
        self._t = time.perf_counter()

    def resume(self) -> None:
        """Start timing afresh (time spent elsewhere is not this clock's)."""
        self._t = time.perf_counter()

    def lap(self, name: str) -> None:
        now = time.perf_counter()
        self.total[name] = self.total.get(name, 0.0) + now - self._t
        self._t = now


@dataclass(eq=False)
class Run:
    """One optimization in progress: its trajectory and what the iterations have found.
    Made by Planner.start, stepped by Planner.advance, judged by Planner.finish."""

    traj: KernelTrajectory
    prior: KernelTrajectory | None = None  # what the norm term pulls towards (None: the line)
    step: float | None = None  # lambda of this run (None: the options'); beta scales with it
    check_seed: bool = False  # the meshes judge the seed itself (a previous certified plan)
    nit: int = 0  # updates made
    status: str = "running"  # then success, collision or invalid
    message: str = ""
    report: ValidationReport | None = None
    elapsed: float = 0.0
    witnesses: list = field(default_factory=list)  # (time, pair) the mesh check found
    history: dict = field(default_factory=lambda: {"obstacle": [], "smooth": [], "support": []})
    support_points: list = field(default_factory=list)
    clock: _Clock = field(default_factory=_Clock)
    # scratch of the last evaluation, read by the update
    costs: object = None
    Q: object = None
    wit: list = field(default_factory=list)
    points: object = None
    rows: object = None
    speed: object = None

    @property
    def obstacle(self) -> float:
        """The obstacle cost at the last evaluation (inf before the first)."""
        return self.history["obstacle"][-1] if self.history["obstacle"] else np.inf


class Planner:
    """One problem's planner: kernel, workspace cost, collision checker and scratch data,
    built once and reused by every optimization from a new seed (multi-start)."""

    def __init__(
        self,
        problem: Problem,
        options: PlannerOptions | None = None,
        checker: CollisionChecker | None = None,
    ):
        t0 = time.perf_counter()
        self.problem = problem
        self.options = options = options or PlannerOptions()
        robot, scene = problem.robot, problem.scene
        self.data = robot.create_data()
        self.checker = checker or CollisionChecker(robot, scene)
        ends = (("start", problem.start),) + (
            (("goal", problem.goal),) if not problem.goal_set else ()
        )
        for what, q in ends:  # a goal set's first goal may collide: the goal slides off
            free, pair = self.checker.state_is_free(q)
            if not free:
                raise PlanningInputError(f"{what} configuration is in collision ({pair})")
        self.kernel = make_kernel(problem, options)
        self.limits = limit_targets(self.straight(), robot.lower, robot.upper, options.limit_margin)
        self.workspace = WorkspaceCost(
            robot, scene, problem.start, problem.goal, options.margin, options.endpoint_ramp,
            tolerate_goal=not problem.goal_set,
        )  # fmt: skip
        travel = np.abs(problem.goal - problem.start).max()
        n_samples = max(options.min_samples, int(np.ceil(travel / options.sample_step)))
        self.samples = (np.arange(n_samples) + 0.5) / n_samples
        if options.cost == "quadrature":
            self.cost_times, self.cost_weights = gauss_legendre(options.n_quadrature)
        elif options.cost == "integral":
            self.cost_times = np.arange(1, options.n_waypoints + 1) / (options.n_waypoints + 1)
            self.cost_weights = np.full(self.cost_times.size, 1.0 / (options.n_waypoints + 1))
        else:
            self.cost_times, self.cost_weights = np.empty(0), np.empty(0)
        self.deadline: float | None = None  # time.perf_counter() value past which runs stop
        self.setup_time = time.perf_counter() - t0

    def late(self) -> bool:
        """Whether the deadline has passed."""
        return self.deadline is not None and time.perf_counter() > self.deadline

    def remaining(self) -> float | None:
        """Seconds to the deadline (None without one; at least a microsecond)."""
        if self.deadline is None:
            return None
        return max(self.deadline - time.perf_counter(), 1e-6)

    def straight(self) -> KernelTrajectory:
        """Algorithm 1's seed: the straight line from start to goal."""
        return KernelTrajectory.straight(self.problem.start, self.problem.goal, self.kernel)

    def _witness(self, traj: KernelTrajectory, t: float, pair: int):
        """Hull distance of a pair the mesh check found colliding, at time t, and its
        joint-space gradient: the exact geometry's own correction where spheres are coarse."""
        robot, checker = self.problem.robot, self.checker
        q = traj([t])[0]
        d, p1, p2, n = checker.witness(q, pair)
        gm = checker.geometry_model
        j1 = gm.geometryObjects[int(checker.pair_a[pair])].parentJoint
        grad = -robot.point_jacobian(q, j1, p1, self.data).T @ n
        if checker.is_self[pair]:
            j2 = gm.geometryObjects[int(checker.pair_b[pair])].parentJoint
            grad += robot.point_jacobian(q, j2, p2, self.data).T @ n
        return t, d, grad

    def start(
        self,
        seed: KernelTrajectory | None = None,
        anchored: bool = False,
        step: float | None = None,
    ) -> Run:
        """A new optimization from `seed` (default: the straight line), not yet stepped.

        The RKHS-norm term pulls the trajectory towards the straight line (the paper's
        prior); `anchored` makes the seed itself the prior, for a seed that already knows
        the way round the obstacles (a sampling planner's path), which the pull towards the
        line would otherwise drag back through them. `step` is this run's lambda (default:
        the options'), beta scaled with it so the norm term shrinks by the same factor."""
        if step is not None and not (np.isfinite(step) and step > 0):
            raise PlanningInputError(f"impossible step {step!r} (need a positive step)")
        traj = self.straight()
        if seed is not None:  # a seed fitted elsewhere may pass a limit its path only touched
            traj = constrain(seed, self.limits)
        return Run(traj, prior=traj if anchored else None, step=step)

    def optimize(
        self,
        seed: KernelTrajectory | None = None,
        max_iterations: int | None = None,
        callback: Callable[[int, KernelTrajectory, dict], bool | None] | None = None,
    ) -> PlanResult:
        """Optimize from `seed` (default: the straight line); the result is verified by the
        dense check. `callback(iteration, trajectory, info)` runs after every update;
        returning True stops the optimization (the trajectory is still validated)."""
        n_max = self.options.max_iterations if max_iterations is None else max_iterations
        return self.finish(self.advance(self.start(seed), n_max, callback))

    def advance(
        self,
        run: Run,
        iterations: int,
        callback: Callable[[int, KernelTrajectory, dict], bool | None] | None = None,
    ) -> Run:
        """Up to `iterations` more updates of `run`, fewer if the dense check passes (or
        finds the trajectory invalid) on the way, or the deadline passes. Runs can be
        resumed in any order."""
        if run.status != "running":
            raise PlanningInputError(
                f"this run is already decided ({run.status}); start a new one to go on"
            )
        t0 = time.perf_counter()
        run.clock.resume()
        for _ in range(iterations):
            if self.late():
                break
            if not self._evaluate(run, validate=self.options.stop_when_clear):
                break
            self._update(run)
            if callback is not None and callback(run.nit - 1, run.traj, {"costs": run.costs}):
                break
        run.elapsed += time.perf_counter() - t0
        return run

    def finish(self, run: Run) -> PlanResult:
        """The verdict on `run` as it stands: the dense check decides."""
        t0 = time.perf_counter()
        run.clock.resume()
        if run.status == "running" and self.late():
            run.status, run.message = "time_limit", f"time limit reached after {run.nit} iterations"
        if run.status == "running":
            self._evaluate(run, validate=False)  # the final costs, for the history
            run.report = report = self._check(run.traj)
            run.clock.lap("validation")
            if report.timed_out:
                run.status, run.message = "time_limit", report.reason
            elif report.ok:
                run.status, run.message = "success", ""
            else:
                run.status = "collision" if report.collision_pair is not None else "invalid"
                run.message = report.reason
                if run.nit:
                    run.message = f"{report.reason} after {run.nit} iterations"
        run.elapsed += time.perf_counter() - t0
        status = "invalid_trajectory" if run.status == "invalid" else run.status
        if status == "success":  # what was certified cannot change afterwards
            run.traj.freeze()
        return PlanResult(
            success=status == "success",
            status=status,
            message=run.message,
            trajectory=run.traj,
            joint_names=self.problem.robot.joint_names,
            nit=run.nit,
            obstacle_cost=run.history["obstacle"],
            smoothness=run.history["smooth"],
            support_size=run.history["support"],
            timings=run.clock.total,
            planning_time=run.elapsed,
            validation=run.report,
            support_points=run.support_points,
        )

    def _check(self, traj: KernelTrajectory, collect: int = 1) -> ValidationReport:
        """The dense check and certificate of traj against this problem's start and goal
        (with a goal set: its own end, which must meet the pose)."""
        problem = self.problem
        report = self.checker.check(
            traj, collect=collect, deadline=self.deadline, ends=problem.ends(traj)
        )
        if report.ok and not problem.goal_reached(traj.goal):
            return dataclasses.replace(
                report, ok=False, reason="the trajectory's end has left the pose goal"
            )
        return report

    def _slid(self, traj: KernelTrajectory, times: np.ndarray, grads: np.ndarray, lam: float):
        """The goal-set step: the trajectory's end moved along the self-motion that keeps
        the pose goal (the null space of the frame's Jacobian), down the obstacle cost's
        gradient with respect to the end, then put back on the pose by damped least squares.
        With xi(t) = start + t (goal - start) + f(t) and f(1) = 0, that gradient is
        sum_i t_i g_i over the functional gradient's terms; the step is the kernel step's
        1 / lambda, at most GOAL_STEP rad. Unchanged where the pose cannot be re-met."""
        from .cartesian import reach

        problem, robot = self.problem, self.problem.robot
        goal = problem.pose_goal
        g = times @ grads
        q = traj.goal
        model, data = robot.model, self.data.data
        fid = model.getFrameId(goal.frame)
        J = pin.computeFrameJacobian(model, data, robot.full_configuration(q), fid, pin.LOCAL)
        J = J[:, : robot.dof]
        step = -(np.eye(robot.dof) - np.linalg.pinv(J) @ J) @ g / lam
        step *= min(1.0, GOAL_STEP / max(np.abs(step).max(), 1e-12))
        moved = reach(
            robot, np.clip(q + step, robot.lower, robot.upper), goal.frame_target, goal.frame
        )
        if moved is None or not goal.met_by(robot, moved):
            return traj
        return KernelTrajectory(traj.start, moved, traj.kernel, traj.times, traj.coeffs)

    def _evaluate(self, run: Run, validate: bool) -> bool:
        """Costs at the current trajectory, and the dense check when it is due; False
        once the run is decided (it passed, or its trajectory is invalid)."""
        options, robot, traj, clock = self.options, self.problem.robot, run.traj, run.clock
        t = np.unique(
            np.concatenate([self.samples, self.cost_times, [w for w, _ in run.witnesses]])
        )
        run.Q = traj(t)
        placements = robot.joint_placements(run.Q)
        clock.lap("kinematics")
        run.costs = costs = self.workspace.evaluate(t, placements)
        run.wit = [self._witness(traj, tw, pair) for tw, pair in run.witnesses]
        clock.lap("distance")
        if options.cost == "max":
            run.points = max_points(costs.cost, options.n_sections)
            value = float(run.points.cost.sum())
        else:
            rows = np.searchsorted(t, self.cost_times)
            speed = np.linalg.norm(traj(self.cost_times, 1), axis=1)
            value = float(np.sum(self.cost_weights * speed * costs.cost[rows].sum(axis=1)))
            run.rows, run.speed = rows, speed
        run.history["obstacle"].append(value)
        run.history["smooth"].append(waypoint_smoothness(traj.sample(100)[1]))
        run.history["support"].append(traj.support_size)
        worst = costs.distance.min(initial=np.inf)
        if not validate:
            return True

        # The spheres over-cover the meshes: once they penetrate by less than the slack,
        # let the mesh check decide (every few iterations; at once when fully clear).
        it = run.nit
        witnessed = all(d >= WITNESS_CLEAR for _, d, _ in run.wit)
        slack_ok = it >= options.slack_after and worst >= -options.validate_slack
        due = worst >= 0.0 or (slack_ok and it % options.validate_every == 0)
        due = due or (it == 0 and run.check_seed)
        if not (witnessed and due):
            return True
        run.report = report = self._check(traj, WITNESS_RUNS)
        clock.lap("validation")
        if report.timed_out:
            run.message = report.reason
            return False
        if report.ok:
            run.status, run.message = "success", ""
            return False
        run.message = report.reason
        if report.collision_pair is None:
            run.status = "invalid"
            return False
        run.witnesses.extend(report.collisions)
        return True

    def _update(self, run: Run) -> None:
        """One functional gradient step from the costs `_evaluate` left in `run`."""
        options, robot, workspace = self.options, self.problem.robot, self.workspace
        data = self.data
        traj, costs, Q, t = run.traj, run.costs, run.Q, run.costs.t
        lam, beta = options.step, options.beta
        if run.step is not None:
            lam, beta = run.step, beta * run.step / lam
        if options.cost == "max":
            points = run.points
            grad_times = t[points.sample]
            if options.body_points == "all":
                grads = np.array(
                    [
                        workspace.gradient(costs, s, np.flatnonzero(costs.cost[s] > 0), Q[s], data)
                        for s in points.sample
                    ]
                ).reshape(-1, robot.dof)
            else:
                rows = points.sample
                grads = workspace.gradients(costs, rows, points.body, Q[rows], data)
            run.support_points += [
                (float(t[s]), int(costs.first[s, m]))
                for s, m in zip(points.sample, points.body, strict=True)
            ]
        elif options.cost == "quadrature":
            # the arc-length weight |xi'(t)| is frozen at its current value: a deliberate
            # approximation (its own derivative would add a term along xi' that shortens
            # the path where it is costly, which the RKHS norm already does)
            grad_times = self.cost_times
            grads = np.zeros((run.rows.size, robot.dof))
            for k, s in enumerate(run.rows):
                terms = np.flatnonzero(costs.cost[s] > 0)
                if terms.size:
                    g = workspace.gradient(costs, s, terms, Q[s], data)
                    grads[k] = self.cost_weights[k] * run.speed[k] * g
        else:
            rows, cost_times = run.rows, self.cost_times
            grad_times = cost_times
            ends = traj(np.concatenate([[0.0], cost_times, [1.0]]))
            X = robot.sphere_centers(ends)
            ddX = (X[2:] - 2.0 * X[1:-1] + X[:-2]) * (options.n_waypoints + 1) ** 2
            grads = chomp_gradient(
                workspace,
                costs,
                rows,
                Q[rows],
                traj(cost_times, 1),
                ddX,
                self.cost_weights[0],
                data,
            )
        for tw, d, grad_d in run.wit:
            c, dc = hinge(d, WITNESS_MARGIN)
            if c > 0:
                grad_times = np.append(grad_times, tw)
                grads = np.vstack([grads, dc * grad_d])
        run.clock.lap("jacobian")
        # Gradient projection: no step pushes a joint further into a limit it is held at.
        q = traj(grad_times)
        active = 2.0 * options.limit_margin
        into = ((q >= robot.upper - active) & (grads < 0)) | (
            (q <= robot.lower + active) & (grads > 0)
        )
        grads = np.where(into, 0.0, grads)
        if self.problem.goal_set:
            traj = self._slid(traj, grad_times, grads, lam)
        traj = traj.scaled(1.0 - beta / lam)
        if run.prior is not None:
            traj = traj.added(run.prior.times, beta / lam * run.prior.coeffs)
        traj = traj.added(grad_times, -grads / lam)
        run.traj = constrain(traj, self.limits)
        run.nit += 1
        run.clock.lap("update")


def plan(
    problem: Problem,
    options: PlannerOptions | None = None,
    callback: Callable[[int, KernelTrajectory, dict], bool | None] | None = None,
    seed: KernelTrajectory | None = None,
    time_limit: float | None = None,
) -> PlanResult:
    """Plan from problem.start to problem.goal from one seed (default: the straight line);
    success means the dense exact check and the certificate passed. The planning time
    includes the set-up; `time_limit` (s; and the problem's own, whichever is shorter)
    cuts the optimization short, status "time_limit"."""
    t0 = time.perf_counter()
    limit = deadline_after(t0, time_limit, problem.time_limit)
    planner = Planner(problem, options)
    planner.deadline = limit
    result = planner.optimize(seed, callback=callback)
    result.timings["setup"] = planner.setup_time
    result.planning_time = time.perf_counter() - t0
    return result


def deadline_after(t0: float, *limits: float | None) -> float | None:
    """The time.perf_counter() value `min(limits)` seconds after t0 (None without limits)."""
    given = [time_limit_seconds(x) for x in limits if x is not None]
    return t0 + min(given) if given else None


def chomp_options(eta: float = 1000.0, smoothness: float = 25.0, **changes) -> PlannerOptions:
    """CHOMP as an instance of the same optimizer: the waypoint kernel A^-1 on
    `n_waypoints` waypoints (the covariant update), CHOMP's integral cost over all
    waypoints, joints uncoupled.

    `eta` and `smoothness` (lambda_s) are in CHOMP's own units (the paper ran CHOMP with
    eta = 200 on its 7-DOF arm; on our counter-top problems eta = 200 oscillates and leaves
    the joint limits, eta = 1000 solves them, hence the default), where A = K^T K and the
    obstacle gradient is not weighted by dt. With the RKHS normalization used here (A / dt,
    dt-weighted gradients) they become step = eta dt^2 and beta = smoothness dt^2, and the
    update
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
