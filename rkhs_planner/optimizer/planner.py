"""The planner loop: one problem's `Planner`, its runs' evaluate-judge-step iterations, and
`plan`, the paper's single run."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from functools import cached_property

import numpy as np

from ..collision import CollisionModel
from ..cost import (
    WorkspaceCost,
    chomp_gradient,
    gauss_legendre,
    max_points,
    quadrature_gradient,
)
from ..errors import PlanningInputError
from ..problem import Problem
from ..result import PlanResult
from ..settings import ANCHORED_DAMPING_MAX, TRIAL_MAX_SPLITS, WITNESS_RUNS
from ..threads import one_blas_thread
from ..trajectory import KernelTrajectory
from ..validation import CollisionChecker, ValidationReport
from .clock import deadline_after, is_past, seconds_left
from .constraints import constrain, limit_targets
from .goal_set import slide_goal
from .kernel import make_kernel
from .options import PlannerOptions
from .run import Evaluation, Run
from .witnesses import with_witness_terms, witness_distance, witnesses_clear

_DEFAULTS = PlannerOptions()  # frozen: one instance serves every planner given none

# callback(iteration, trajectory, {"costs": CostSamples}) after each update; True stops
Callback = Callable[[int, KernelTrajectory, dict], bool | None]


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
        self.options = options = options or _DEFAULTS
        robot, scene = problem.robot, problem.scene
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

    @cached_property
    def data(self):
        """The robot's scratch data (pinocchio's), made on first use: only a witness
        distance or a goal-set step needs it, and making it costs 0.2 ms a planner."""
        return self.problem.robot.create_data()

    def late(self) -> bool:
        """Whether the deadline has passed."""
        return is_past(self.deadline)

    def remaining(self) -> float | None:
        """Seconds to the deadline (None without one; at least a microsecond)."""
        return seconds_left(self.deadline)

    def straight(self) -> KernelTrajectory:
        """Algorithm 1's seed: the straight line from start to goal."""
        return KernelTrajectory.straight(self.problem.start, self.problem.goal, self.kernel)

    def scene_came_closer(self, traj: KernelTrajectory, before: CollisionModel) -> bool:
        """Whether this problem's scene comes nearer to the robot along `traj` (at the
        optimizer's samples) than the scene of `before` (the CollisionModel a previous plan
        was certified in) did: at some state the smallest robot-scene sphere bound is
        lower. Unchanged objects give the same bounds to the bit."""
        Q = traj(self.samples)
        now, then = (
            m.lower_bounds(Q)[:, m.scene_pairs].min(axis=1, initial=np.inf)
            for m in (self.checker.model, before)
        )
        return bool(np.any(now < then))

    def start(
        self,
        seed: KernelTrajectory | None = None,
        anchored: bool = False,
        step: float | None = None,
        grazes: float = 0.0,
    ) -> Run:
        """A new optimization from `seed` (default: the straight line), not yet stepped.

        The RKHS-norm term pulls the trajectory towards the straight line (the paper's
        prior); `anchored` makes the seed itself the prior, for a seed that already knows
        the way round the obstacles (a sampling planner's path), which the pull towards the
        line would otherwise drag back through them. `step` is this run's lambda (default:
        the options'), beta scaled with it so the norm term shrinks by the same factor.
        `grazes` (m): how deep the seed's spheres may penetrate by design (a path drawn on
        spheres that much smaller, `RELAXED_SHRINK`); the meshes then judge the run once
        its spheres penetrate less than the options' `validate_slack` plus that, as they
        judge any run within the slack: the spheres over-cover the meshes, and only the
        meshes' witnesses can push such a path out where the spheres would block its
        narrow way."""
        if step is not None and not (np.isfinite(step) and step > 0):
            raise PlanningInputError(f"impossible step {step!r} (need a positive step)")
        if not (np.isfinite(grazes) and grazes >= 0):
            raise PlanningInputError(f"impossible grazes {grazes!r} (need a depth >= 0 m)")
        traj = self.straight()
        if seed is not None:  # a seed fitted elsewhere may pass a limit its path only touched
            traj = constrain(seed, self.limits)
        return Run(traj, prior=traj if anchored else None, step=step, grazes=grazes)

    def tried_as_is(self, run: Run) -> Run:
        """`run`, its seed first judged by the meshes as it is where its spheres penetrate
        less than its `slack`, only a pass counting (`Run.seed_failure_counts`): a path
        found otherwise (drawn on smaller spheres) may already clear the meshes."""
        run.judge_seed_above = -self.slack(run)
        run.seed_failure_counts = False
        return run

    def slack(self, run: Run) -> float:
        """How deep (m) run's spheres may still penetrate when the meshes judge it: the
        options' `validate_slack`, plus the depth its seed grazes by design."""
        return self.options.validate_slack + run.grazes

    def optimize(
        self,
        seed: KernelTrajectory | None = None,
        max_iterations: int | None = None,
        callback: Callback | None = None,
    ) -> PlanResult:
        """Optimize from `seed` (default: the straight line); the result is verified by the
        dense check. `callback(iteration, trajectory, info)` runs after every update;
        returning True stops the optimization (the trajectory is still validated)."""
        n_max = self.options.max_iterations if max_iterations is None else max_iterations
        return self.finish(self.advance(self.start(seed), n_max, callback))

    def advance(self, run: Run, iterations: int, callback: Callback | None = None) -> Run:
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
            evaluation = self._evaluate(run)
            if self.options.stop_when_clear and not self._judge(run, evaluation):
                break
            self._update(run, evaluation)
            if callback is not None and callback(
                run.nit - 1, run.traj, {"costs": evaluation.costs}
            ):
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
            self._evaluate(run)  # the final costs, for the history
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

    def _check(
        self, traj: KernelTrajectory, collect: int = 1, verdict_only: bool = False
    ) -> ValidationReport:
        """The dense check and certificate of traj against this problem's start and goal
        (with a goal set: its own end, which must meet the pose); `verdict_only` (a trial
        of a seed as it is): `CollisionChecker.verdict` within TRIAL_MAX_SPLITS, no
        collisions collected."""
        problem, ends = self.problem, self.problem.ends(traj)
        if verdict_only:
            report = self.checker.verdict(traj, ends, self.deadline, TRIAL_MAX_SPLITS)
        else:
            report = self.checker.check(traj, collect=collect, deadline=self.deadline, ends=ends)
        if report.ok and not problem.goal_reached(traj.goal):
            return dataclasses.replace(
                report, ok=False, reason="the trajectory's end has left the pose goal"
            )
        return report

    def _evaluate(self, run: Run) -> Evaluation:
        """The costs at the run's current trajectory, recorded in its history."""
        options, robot, traj, clock = self.options, self.problem.robot, run.traj, run.clock
        t = self.samples  # sorted and distinct already
        if run.witnesses or self.cost_times.size:
            t = np.unique(np.concatenate([t, self.cost_times, [w for w, _ in run.witnesses]]))
        Q = traj(t)
        placements = robot.joint_placements(Q)
        clock.lap("kinematics")
        costs = self.workspace.evaluate(t, placements)
        witnesses = [
            witness_distance(robot, self.checker, self.data, traj, tw, pair)
            for tw, pair in run.witnesses
        ]
        clock.lap("distance")
        if options.cost == "max":
            points = max_points(costs.cost, options.n_sections)
            value = float(points.cost.sum())
            evaluation = Evaluation(costs, Q, witnesses, value, points=points)
        else:
            rows = np.searchsorted(t, self.cost_times)
            speed = np.linalg.norm(traj(self.cost_times, 1), axis=1)
            value = float(np.sum(self.cost_weights * speed * costs.cost[rows].sum(axis=1)))
            evaluation = Evaluation(costs, Q, witnesses, value, rows=rows, speed=speed)
        run.history["obstacle"].append(value)
        run.history["smooth"].append(traj)
        run.history["support"].append(traj.support_size)
        return evaluation

    def _judge(self, run: Run, evaluation: Evaluation) -> bool:
        """The dense check when it is due; False once the run is decided (it passed, or its
        trajectory is invalid) or the check ran out of time."""
        options = self.options
        # The spheres over-cover the meshes: once they penetrate by less than the slack,
        # let the mesh check decide (every few iterations; at once when fully clear).
        worst = evaluation.costs.distance.min(initial=np.inf)
        it = run.nit
        slack_ok = it >= options.slack_after and worst >= -self.slack(run)
        due = worst >= 0.0 or (slack_ok and it % options.validate_every == 0)
        due = due or (it == 0 and worst >= run.judge_seed_above)
        if not (witnesses_clear(evaluation.witnesses) and due):
            return True
        trial = it == 0 and not run.seed_failure_counts  # only its success counts
        run.report = report = self._check(run.traj, WITNESS_RUNS, verdict_only=trial)
        run.clock.lap("validation")
        if report.timed_out:
            run.message = report.reason
            return False
        if report.ok:
            run.status, run.message = "success", ""
            return False
        if trial:
            return True
        run.message = report.reason
        if report.collision_pair is None:
            run.status = "invalid"
            return False
        run.witnesses.extend(report.collisions)
        return True

    def _gradient(self, run: Run, evaluation: Evaluation) -> tuple[np.ndarray, np.ndarray]:
        """The functional gradient's terms of the options' cost: (times, gradients (n, D))
        with the witness terms; the max cost records its support points in `run`."""
        options, robot, workspace = self.options, self.problem.robot, self.workspace
        traj = run.traj
        costs, Q, t = evaluation.costs, evaluation.Q, evaluation.costs.t
        if options.cost == "max":
            points = evaluation.points
            grad_times = t[points.sample]
            if options.body_points == "all":
                grads = np.array(
                    [
                        workspace.gradient(costs, s, np.flatnonzero(costs.cost[s] > 0), Q[s])
                        for s in points.sample
                    ]
                ).reshape(-1, robot.dof)
            else:
                rows = points.sample
                grads = workspace.gradients(costs, rows, points.body, Q[rows])
            run.support_points += [
                (float(t[s]), int(costs.first[s, m]))
                for s, m in zip(points.sample, points.body, strict=True)
            ]
        elif options.cost == "quadrature":
            grad_times = self.cost_times
            grads = quadrature_gradient(
                workspace,
                costs,
                evaluation.rows,
                Q[evaluation.rows],
                self.cost_weights,
                evaluation.speed,
            )
        else:
            rows, cost_times = evaluation.rows, self.cost_times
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
            )
        return with_witness_terms(grad_times, grads, evaluation.witnesses)

    def _update(self, run: Run, evaluation: Evaluation) -> None:
        """One functional gradient step down the costs of `evaluation`, then the
        constraints restored."""
        options, robot, traj = self.options, self.problem.robot, run.traj
        lam, beta = options.step, options.beta
        if run.step is not None:
            lam, beta = run.step, beta * run.step / lam
        grad_times, grads = self._gradient(run, evaluation)
        run.clock.lap("jacobian")
        # Gradient projection: no step pushes a joint further into a limit it is held at
        # (within twice the limit margin of it: the targets of `constrain` lie one inside).
        q = traj(grad_times)
        active = 2.0 * options.limit_margin
        into = ((q >= robot.upper - active) & (grads < 0)) | (
            (q <= robot.lower + active) & (grads > 0)
        )
        grads = np.where(into, 0.0, grads)
        if self.problem.goal_set:
            traj = slide_goal(self.problem, self.data, traj, grad_times, grads, lam)
        traj = traj.scaled(1.0 - beta / lam)
        if run.prior is not None:
            traj = traj.added(run.prior.times, beta / lam * run.prior.coeffs)
            _damp(run)
        traj = traj.added(grad_times, -grads / (lam * run.damping))
        run.traj = constrain(traj, self.limits)
        run.nit += 1
        run.clock.lap("update")


def _damp(run: Run) -> None:
    """An anchored run's divisor of its obstacle step (ANCHORED_DAMPING_MAX): doubled after
    a step that raised the obstacle cost, halved back toward 1 after one that lowered it."""
    costs = run.history["obstacle"]
    if len(costs) < 2 or costs[-1] == costs[-2]:
        return
    if costs[-1] > costs[-2]:
        run.damping = min(2.0 * run.damping, ANCHORED_DAMPING_MAX)
    else:
        run.damping = max(0.5 * run.damping, 1.0)


@one_blas_thread
def plan(
    problem: Problem,
    options: PlannerOptions | None = None,
    callback: Callback | None = None,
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
