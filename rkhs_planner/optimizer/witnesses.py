"""Witness terms: pairs the exact mesh check found colliding, as extra cost terms.

The body spheres over-cover the meshes; where they are coarse, a run can clear its spheres'
cost and still collide. The mesh check then reports the colliding (time, pair) runs, and
each later iteration adds a hinge on that pair's exact hull distance at that time.
"""

from __future__ import annotations

import numpy as np

from ..cost import hinge
from ..robot import Robot
from ..settings import WITNESS_CLEAR, WITNESS_MARGIN
from ..trajectory import KernelTrajectory
from ..validation import CollisionChecker

Witness = tuple[float, float, np.ndarray]  # (time, hull distance (m), its joint gradient)


def witness_distance(
    robot: Robot, checker: CollisionChecker, data, traj: KernelTrajectory, t: float, pair: int
) -> Witness:
    """Hull distance of a pair the mesh check found colliding, at time t, and its
    joint-space gradient: the exact geometry's own correction where spheres are coarse.
    `data` is the planner's robot data (scratch)."""
    q = traj([t])[0]
    d, p1, p2, n = checker.witness(q, pair)
    gm = checker.geometry_model
    j1 = gm.geometryObjects[int(checker.pair_a[pair])].parentJoint
    grad = -robot.point_jacobian(q, j1, p1, data).T @ n
    if checker.is_self[pair]:
        j2 = gm.geometryObjects[int(checker.pair_b[pair])].parentJoint
        grad += robot.point_jacobian(q, j2, p2, data).T @ n
    return t, d, grad


def witnesses_clear(witnesses: list[Witness]) -> bool:
    """Whether every witnessed pair is past WITNESS_CLEAR (the mesh check may run again)."""
    return all(d >= WITNESS_CLEAR for _, d, _ in witnesses)


def with_witness_terms(
    times: np.ndarray, grads: np.ndarray, witnesses: list[Witness]
) -> tuple[np.ndarray, np.ndarray]:
    """The functional gradient's (times, gradients) with the hinge of every witness still
    within WITNESS_MARGIN appended."""
    for tw, d, grad_d in witnesses:
        c, dc = hinge(d, WITNESS_MARGIN)
        if c > 0:
            times = np.append(times, tw)
            grads = np.vstack([grads, dc * grad_d])
    return times, grads
