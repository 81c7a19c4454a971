"""Pose goals: MoveIt position and orientation constraints, met by inverse kinematics.

A request whose `goal_constraints[0]` holds `position_constraints` and
`orientation_constraints` (MoveIt's message layout) asks for a link's pose, not a joint
configuration. `parse_pose_goal` reads it; `ik_solutions` finds several configurations that
meet it (pinocchio, damped least squares from diverse seeds), each within the joint limits
and free of collision at the problem's finger opening; the planner then plans to the best
of them (the closest to the start), "best of k IK solutions".
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .errors import PlanningInputError
from .ik import damped_least_squares
from .optimizer.clock import is_past
from .robot import Robot
from .settings import (
    IK_DAMPING,
    IK_ITERATIONS,
    IK_MORE_SEEDS,
    IK_SEEDS,
    IK_SOLUTIONS,
    IK_STEP,
    REPAIR_MARGIN,
    REPAIR_STEP,
    REPAIR_STEPS,
)
from .settings import IK_POSITION_TOL as POSITION_TOL
from .settings import IK_ROTATION_TOL as ROTATION_TOL


@dataclass(frozen=True)
class PoseGoal:
    """A point fixed to `frame` (its `offset` in the frame) to be at `position`, the frame
    oriented as `rotation` within the absolute `axis_tolerance` about x, y, z (rad)."""

    frame: str
    position: np.ndarray
    rotation: np.ndarray
    offset: np.ndarray
    position_tolerance: float  # m: the constraint region's radius (or half its box diagonal)
    axis_tolerance: np.ndarray

    def error(self, robot: Robot, q: np.ndarray) -> tuple[float, float]:
        """Position error (m) and largest axis error (rad) of configuration q."""
        M = frame_pose(robot, q, self.frame)
        position = M.act(self.offset)
        rotation = np.abs(pin.log3(self.rotation.T @ M.rotation))
        return float(np.linalg.norm(position - self.position)), float(rotation.max())

    @classmethod
    def at(
        cls, frame: str, M: pin.SE3, position_tolerance: float = 1e-3, axis_tolerance: float = 0.01
    ) -> PoseGoal:
        """The goal of putting `frame` itself at placement M (no offset point)."""
        return cls(
            frame,
            np.array(M.translation, dtype=float),
            np.array(M.rotation, dtype=float),
            np.zeros(3),
            position_tolerance,
            np.full(3, float(axis_tolerance)),
        )

    @property
    def frame_target(self) -> pin.SE3:
        """The placement of `frame` that puts its offset point at `position` with the goal's
        rotation."""
        return pin.SE3(self.rotation, self.position - self.rotation @ self.offset)

    def met_by(self, robot: Robot, q: np.ndarray) -> bool:
        """Whether q meets the goal within its tolerances, at most 1 mm and 0.01 rad."""
        p, r = self.error(robot, q)
        return p <= min(self.position_tolerance, 1e-3) and r <= min(
            float(self.axis_tolerance.min()), 0.01
        )


def frame_pose(robot: Robot, q: np.ndarray, frame: str) -> pin.SE3:
    """`Robot.frame_pose`: where `frame` is at arm configuration q."""
    return robot.frame_pose(q, frame)


def _xyz(value, what: str, n: int = 3) -> np.ndarray:
    from .scene import _vector

    names = ("x", "y", "z", "w")[:n]
    return _vector(value, names, what)


def parse_pose_goal(goal: dict, robot: Robot) -> PoseGoal:
    """The pose goal of a MoveIt goal constraint (its first position and orientation
    constraint); PlanningInputError with the reason for anything malformed."""
    from .scene import quaternion_matrix

    try:
        pc = goal["position_constraints"][0]
        oc = goal["orientation_constraints"][0]
    except (KeyError, IndexError, TypeError) as exc:
        raise PlanningInputError(
            "a pose goal needs position_constraints and orientation_constraints"
        ) from exc
    frame = pc.get("link_name")
    if not isinstance(frame, str) or not robot.model.existFrame(frame):
        raise PlanningInputError(f"pose goal: no link or frame {frame!r} in the model")
    if oc.get("link_name", frame) != frame:
        raise PlanningInputError("pose goal: position and orientation name different links")
    offset = _xyz(pc.get("target_point_offset", [0, 0, 0]), "target_point_offset")
    region = pc.get("constraint_region") or {}
    try:
        pose = region["primitive_poses"][0]
        prim = (region.get("primitives") or [{"type": "sphere", "dimensions": [1e-3]}])[0]
    except (KeyError, IndexError, TypeError) as exc:
        raise PlanningInputError("pose goal: constraint_region needs primitive_poses") from exc
    position = _xyz(pose.get("position"), "constraint_region position")
    dims = np.asarray(prim.get("dimensions", []), dtype=float)
    if dims.size == 0 or not np.all(np.isfinite(dims)) or np.any(dims <= 0):
        raise PlanningInputError(f"pose goal: constraint_region dimensions {dims.tolist()}")
    kind = str(prim.get("type", "sphere")).lower()
    tolerance = float(dims[0]) if kind == "sphere" else float(0.5 * np.linalg.norm(dims))
    rotation = quaternion_matrix(_xyz(oc.get("orientation"), "orientation", 4), "orientation")
    tol = []
    for axis in "xyz":
        value = oc.get(f"absolute_{axis}_axis_tolerance", 0.01)
        if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
            raise PlanningInputError(
                f"pose goal: absolute_{axis}_axis_tolerance must be >= 0, got {value!r}"
            )
        tol.append(float(value))
    return PoseGoal(frame, position, rotation, offset, tolerance, np.array(tol))


def ik_solutions(
    robot: Robot,
    goal: PoseGoal,
    start: np.ndarray,
    free=None,
    n_solutions: int = IK_SOLUTIONS,
    n_seeds: int = IK_SEEDS,
    more_seeds: int = IK_MORE_SEEDS,
    rng_seed: int = 0,
    scene=None,
    deadline: float | None = None,
) -> list[np.ndarray]:
    """Up to `n_solutions` distinct configurations that meet the goal within POSITION_TOL
    and ROTATION_TOL, inside the joint limits and, when `free(q)` is given, free of
    collision; ordered by joint-space distance from the start. Seeds: the start and
    `n_seeds` - 1 drawn uniformly within the limits, then, while none has given a free
    solution, more one by one up to `more_seeds`. A round's solutions are judged by `free`
    nearest the start first, until `n_solutions` pass: a collision check costs about as
    much as a solve, so only the answers needed are asked for. With `scene`, a solution
    that collides first slides along the arm's self-motion (the Jacobian's null space) away
    from the scene (`_repaired`). Deterministic for a given `rng_seed`; a `deadline`
    (time.perf_counter() value) stops it between solves."""
    rng = np.random.default_rng(rng_seed)
    seeds = [np.asarray(start, float)]
    seeds += list(rng.uniform(robot.lower, robot.upper, (max(n_seeds, more_seeds) - 1, robot.dof)))
    found: list[np.ndarray] = []

    def nearest_first(qs: list[np.ndarray]) -> list[np.ndarray]:
        return sorted(qs, key=lambda q: float(np.linalg.norm(q - start)))

    rounds = [seeds[:n_seeds]] + [[q0] for q0 in seeds[n_seeds:]]
    for batch in rounds:
        solved: list[np.ndarray] = []
        for q0 in batch:
            if is_past(deadline):
                break
            q = _solve(robot, goal, q0)
            if q is not None and _new(q, solved):
                solved.append(q)
        for q in nearest_first(solved):
            if is_past(deadline):
                break
            if free is not None and not free(q):
                q = _repaired(robot, goal, q, scene, free, deadline) if scene is not None else None
            if q is not None and _new(q, found):
                found.append(q)
            if len(found) >= n_solutions:
                break
        if found or is_past(deadline):
            break
    return nearest_first(found)


def other_solutions(
    robot: Robot, scene, start: np.ndarray, goal: PoseGoal, used: np.ndarray, deadline=None
):
    """Collision-free IK solutions of `goal` other than `used` (the one planned to first),
    lazily: those of the draw of seeds that found it (`ik_solutions`, rng_seed 0), then of
    further draws (rng_seed 1, 2, ...), nearest the start first within a draw; up to
    IK_SOLUTIONS solutions in all, `used` counted, from at most that many draws. A
    `deadline` (time.perf_counter() value) stops the IK between solves."""
    from .validation import CollisionChecker

    checker = CollisionChecker(robot, scene)
    tried = [np.asarray(used, dtype=float)]
    for rng_seed in range(IK_SOLUTIONS):
        if is_past(deadline):
            return
        found = ik_solutions(
            robot, goal, start, lambda q: checker.state_is_free(q)[0],
            rng_seed=rng_seed, scene=scene, deadline=deadline,
        )  # fmt: skip
        for q in found:
            if _new(q, tried):
                tried.append(q)
                yield q
                if len(tried) >= IK_SOLUTIONS:
                    return


def _new(q: np.ndarray, kept: list[np.ndarray]) -> bool:
    """Whether q is more than 1e-3 rad from every configuration kept."""
    return all(np.abs(q - other).max() > 1e-3 for other in kept)


def _solve(robot: Robot, goal: PoseGoal, q0: np.ndarray) -> np.ndarray | None:
    """Damped least squares (`ik.damped_least_squares`) on the frame's 6-D error toward the
    placement that puts the offset point on target, from q0 clipped to the joint limits,
    steps of at most IK_STEP; the configuration if it then meets the goal within
    POSITION_TOL and ROTATION_TOL, else None (also where the error stalled)."""
    found = damped_least_squares(
        robot,
        np.clip(q0, robot.lower, robot.upper),
        goal.frame_target,
        goal.frame,
        IK_DAMPING,
        IK_STEP,
        IK_ITERATIONS,
        position_tol=0.2 * POSITION_TOL,
        rotation_tol=0.2 * ROTATION_TOL,
    )
    if found is None:
        return None
    q = found[0]
    p, r = goal.error(robot, q)
    return q if p <= POSITION_TOL and r <= ROTATION_TOL else None


def _repaired(
    robot: Robot, goal: PoseGoal, q: np.ndarray, scene, free, deadline: float | None = None
) -> np.ndarray | None:
    """Move a pose-meeting configuration along the null space of the frame's Jacobian (the
    7-DOF arm's self-motion, which keeps the pose) down the gradient of how deep its body
    spheres are within REPAIR_MARGIN of the scene, re-solving the pose after each step; the
    first configuration that `free` (the exact meshes) accepts, else None (also once
    `deadline` passes)."""
    model, data = robot.model, robot.model.createData()
    fid = model.getFrameId(goal.frame)
    spheres = robot.spheres
    for _ in range(REPAIR_STEPS):
        if is_past(deadline):
            return None
        C = robot.sphere_centers(q[None])[0]
        d, grad, _ = scene.sphere_distances(C, spheres.radius, gradient_below=REPAIR_MARGIN)
        close = np.flatnonzero(d < REPAIR_MARGIN)
        if not close.size or free(q):
            return q if free(q) else None
        J = robot.sphere_jacobians(q, close)  # (k, 3, dof)
        weight = (REPAIR_MARGIN - d[close])[:, None]
        g = -np.einsum("ki,kij->j", weight * grad[close], J)  # descent of the penetration
        qf = robot.full_configuration(q)
        Jf = pin.computeFrameJacobian(model, data, qf, fid, pin.LOCAL)[:, : robot.dof]
        N = np.eye(robot.dof) - np.linalg.pinv(Jf) @ Jf
        step = -N @ g
        step *= REPAIR_STEP / max(np.abs(step).max(), 1e-12)
        q = _solve(robot, goal, np.clip(q + step, robot.lower, robot.upper))
        if q is None:
            return None
    return None
