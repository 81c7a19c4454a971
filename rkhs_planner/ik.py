"""Inverse kinematics of one frame pose: damped least squares on the frame's 6-D pose error.

The loop runs compiled (numba) on the batched kinematics' chain (`chain.place`): a step
there costs about a microsecond where one through pinocchio's Python calls cost about 50,
and a pose goal solves from several seeds (a retreat chain from several poses). The error
is pinocchio's log6 of M^-1 target in the frame's own coordinates, the Jacobian its LOCAL
frame Jacobian; tests hold both to pinocchio, and every solution a caller keeps is judged
by pinocchio's forward kinematics (`PoseGoal.error`, `Robot.frame_pose`).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
from numba import njit

from . import chain
from .robot import Robot
from .settings import IK_STALL_AFTER as STALL_AFTER
from .settings import IK_STALL_GAIN as STALL_GAIN
from .settings import IK_STALL_SPAN as STALL_SPAN

REACHED, STEPS_DONE, STALLED = 0, 1, 2  # how `_solve` ended


def damped_least_squares(
    robot: Robot,
    q: np.ndarray,
    target: pin.SE3,
    frame: str,
    damping: float,
    max_step: float,
    iterations: int,
    position_tol: float = np.inf,
    rotation_tol: float = np.inf,
    pose_tol: float = np.inf,
) -> tuple[np.ndarray, bool] | None:
    """Move `frame` toward `target` from configuration q: each step solves the frame's 6-D
    error log6(M^-1 target) (in the frame's own coordinates) by damped least squares, is
    cut to at most `max_step` rad on every joint and clipped to the joint limits.

    (q, True) once the error's translation part is shorter than `position_tol`, its
    rotation part below `rotation_tol` on every axis and the whole shorter than
    `pose_tol`; (q, False) after `iterations` steps; None once the error has stalled
    (after STALL_AFTER steps, less than 1% smaller than STALL_SPAN steps before: held at a
    joint limit)."""
    model = robot.model
    fid = model.getFrameId(frame)
    f = model.frames[fid]
    out = np.array(q, dtype=float)
    how = _solve(
        out, np.asarray(robot.fixed_values, dtype=float), *robot._chain,
        int(f.parentJoint), np.ascontiguousarray(f.placement.rotation),
        np.ascontiguousarray(f.placement.translation), np.ascontiguousarray(target.rotation),
        np.ascontiguousarray(target.translation), robot.lower, robot.upper, float(damping),
        float(max_step), int(iterations), float(position_tol), float(rotation_tol),
        float(pose_tol), STALL_AFTER, STALL_SPAN, STALL_GAIN,
    )  # fmt: skip
    if how == STALLED:
        return None
    return out, how == REACHED


def pose_error(robot: Robot, q: np.ndarray, target: pin.SE3, frame: str) -> np.ndarray:
    """The 6-D error log6(M^-1 target) of `frame` at q, as the solver sees it (translation
    part first)."""
    M = robot.frame_pose(q, frame)
    err = np.empty(6)
    _log6(M.rotation.T @ target.rotation, M.rotation.T @ (target.translation - M.translation), err)
    return err


def frame_jacobian(robot: Robot, q: np.ndarray, frame: str) -> np.ndarray:
    """`frame`'s LOCAL Jacobian (6, dof) at q, as the solver computes it."""
    model = robot.model
    f = model.frames[model.getFrameId(frame)]
    iq, parent, R0, p0, kind, axis = robot._chain
    R, p = np.empty((parent.size, 3, 3)), np.empty((parent.size, 3))
    chain.place(robot.full_configuration(q), iq, parent, R0, p0, kind, axis, R, p)
    fj, Rf, pf = int(f.parentJoint), np.empty((3, 3)), np.empty(3)
    _frame_placement(R, p, fj, f.placement.rotation, f.placement.translation, Rf, pf)
    J = np.zeros((6, robot.dof))
    _jacobian(fj, iq, parent, kind, axis, R, p, Rf, pf, J)
    return J


@njit(cache=True)
def _solve(
    q, fixed, iq, parent, R0, p0, kind, axis, fj, Rfl, pfl, Rt, pt, lower, upper, damping,
    max_step, iterations, position_tol, rotation_tol, pose_tol, stall_after, stall_span,
    stall_gain,
):  # fmt: skip
    """The loop of `damped_least_squares` on q (dof,), in place: REACHED, STEPS_DONE or
    STALLED."""
    dof = q.size
    nj = parent.size
    q9 = np.empty(dof + fixed.size)
    q9[dof:] = fixed
    R, p = np.empty((nj, 3, 3)), np.empty((nj, 3))
    Rf, pf = np.empty((3, 3)), np.empty(3)
    Re, pe, err = np.empty((3, 3)), np.empty(3), np.empty(6)
    J = np.zeros((6, dof))
    A, x, step, norms = np.empty((6, 6)), np.empty(6), np.empty(dof), np.empty(iterations)
    for k in range(iterations):
        q9[:dof] = q
        chain.place(q9, iq, parent, R0, p0, kind, axis, R, p)
        _frame_placement(R, p, fj, Rfl, pfl, Rf, pf)
        for u in range(3):  # M^-1 target, in the frame's coordinates
            pe[u] = 0.0
            for v in range(3):
                pe[u] += Rf[v, u] * (pt[v] - pf[v])
                Re[u, v] = 0.0
                for w in range(3):
                    Re[u, v] += Rf[w, u] * Rt[w, v]
        _log6(Re, pe, err)
        lin = math.sqrt(err[0] ** 2 + err[1] ** 2 + err[2] ** 2)
        rot = max(abs(err[3]), abs(err[4]), abs(err[5]))
        norms[k] = math.sqrt(lin * lin + err[3] ** 2 + err[4] ** 2 + err[5] ** 2)
        if lin < position_tol and rot < rotation_tol and norms[k] < pose_tol:
            return REACHED
        if k >= stall_after and norms[k] > stall_gain * norms[k - stall_span]:
            return STALLED
        _jacobian(fj, iq, parent, kind, axis, R, p, Rf, pf, J)
        for u in range(6):  # J J^T + damping I, solved for err by Cholesky (it is SPD)
            for v in range(6):
                s = damping if u == v else 0.0
                for j in range(dof):
                    s += J[u, j] * J[v, j]
                A[u, v] = s
        _cholesky_solve(A, err, x)
        big = 0.0
        for j in range(dof):  # the step J^T x, cut to max_step on its largest joint change
            step[j] = 0.0
            for u in range(6):
                step[j] += J[u, j] * x[u]
            big = max(big, abs(step[j]))
        scale = min(1.0, max_step / max(big, 1e-12))
        for j in range(dof):
            q[j] = min(max(q[j] + scale * step[j], lower[j]), upper[j])
    return STEPS_DONE


@njit(cache=True)
def _frame_placement(R, p, fj, Rfl, pfl, Rf, pf):
    """(Rf, pf) = the world placement of a frame fixed to joint fj at (Rfl, pfl) in that
    joint's frame, from the joint placements (R, p)."""
    for u in range(3):
        pf[u] = p[fj, u]
        for v in range(3):
            pf[u] += R[fj, u, v] * pfl[v]
            Rf[u, v] = 0.0
            for w in range(3):
                Rf[u, v] += R[fj, u, w] * Rfl[w, v]


@njit(cache=True)
def _jacobian(fj, iq, parent, kind, axis, R, p, Rf, pf, J):
    """The LOCAL Jacobian (6, dof) of a frame at (Rf, pf) fixed to joint fj, from the
    joint placements (R, p): each ancestor joint moving a planned coordinate adds its
    world column (`chain.joint_column` at pf) turned into the frame's coordinates."""
    dof = J.shape[1]
    J[:] = 0.0
    a = fj
    while a > 0:
        c = iq[a]
        if c < dof:
            l0, l1, l2, g0, g1, g2 = chain.joint_column(R, p, kind, axis, a, pf)
            for u in range(3):
                J[u, c] = Rf[0, u] * l0 + Rf[1, u] * l1 + Rf[2, u] * l2
                J[3 + u, c] = Rf[0, u] * g0 + Rf[1, u] * g1 + Rf[2, u] * g2
        a = parent[a]


@njit(cache=True)
def _log6(Re, pe, out):
    """out = log6 of the motion (Re, pe): its translation part V(w)^-1 pe first, then the
    rotation vector w = log3(Re), as pinocchio's log6."""
    tr = Re[0, 0] + Re[1, 1] + Re[2, 2]
    c = min(max(0.5 * (tr - 1.0), -1.0), 1.0)
    theta = math.acos(c)
    s = math.sin(theta)
    v0, v1, v2 = Re[2, 1] - Re[1, 2], Re[0, 2] - Re[2, 0], Re[1, 0] - Re[0, 1]
    if theta < 1e-6:
        f = 0.5 * (1.0 + theta * theta / 6.0)
        w0, w1, w2 = f * v0, f * v1, f * v2
    elif s > 1e-4:
        f = 0.5 * theta / s
        w0, w1, w2 = f * v0, f * v1, f * v2
    else:  # near a half turn: the axis n from R = c I + (1 - c) n n^T + s [n]x, its sign
        # from the skew part
        i = 0
        if Re[1, 1] > Re[i, i]:
            i = 1
        if Re[2, 2] > Re[i, i]:
            i = 2
        n = np.empty(3)
        n[i] = math.sqrt(max((Re[i, i] - c) / (1.0 - c), 0.0))
        for j in range(3):
            if j != i:
                n[j] = 0.5 * (Re[i, j] + Re[j, i]) / ((1.0 - c) * max(n[i], 1e-300))
        if n[0] * v0 + n[1] * v1 + n[2] * v2 < 0.0:
            n = -n
        w0, w1, w2 = theta * n[0], theta * n[1], theta * n[2]
    t2 = w0 * w0 + w1 * w1 + w2 * w2
    t = math.sqrt(t2)
    if t < 1e-4:
        alpha = 1.0 - t2 / 12.0 - t2 * t2 / 720.0
        beta = 1.0 / 12.0 + t2 / 720.0
    else:
        st, ct = math.sin(t), math.cos(t)
        alpha = t * st / (2.0 * (1.0 - ct))
        beta = 1.0 / t2 - st / (2.0 * t * (1.0 - ct))
    dot = w0 * pe[0] + w1 * pe[1] + w2 * pe[2]
    out[0] = alpha * pe[0] - 0.5 * (w1 * pe[2] - w2 * pe[1]) + beta * dot * w0
    out[1] = alpha * pe[1] - 0.5 * (w2 * pe[0] - w0 * pe[2]) + beta * dot * w1
    out[2] = alpha * pe[2] - 0.5 * (w0 * pe[1] - w1 * pe[0]) + beta * dot * w2
    out[3], out[4], out[5] = w0, w1, w2


@njit(cache=True)
def _cholesky_solve(A, b, x):
    """x = A^-1 b for a symmetric positive definite A (n, n), by Cholesky (A overwritten
    by its factor)."""
    n = b.size
    for j in range(n):
        s = A[j, j]
        for k in range(j):
            s -= A[j, k] * A[j, k]
        d = math.sqrt(max(s, 1e-300))
        A[j, j] = d
        for i in range(j + 1, n):
            s = A[i, j]
            for k in range(j):
                s -= A[i, k] * A[j, k]
            A[i, j] = s / d
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= A[i, k] * x[k]
        x[i] = s / A[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= A[k, i] * x[k]
        x[i] = s / A[i, i]
