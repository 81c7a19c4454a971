"""Compiled batched kinematics: the joint placements of a serial-tree chain for many
configurations at once, and the world positions of points fixed to its joints.

Pinocchio evaluates one configuration per call; the planner needs a few dozen to a few
thousand per step, so the same recursion oMi[j] = oMi[parent] * jointPlacement[j] *
motion(q_j) runs here as a compiled loop (numba, cached beside this module). Tests hold
it to pinocchio's forwardKinematics.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

REVOLUTE, PRISMATIC = 0, 1


@njit(cache=True)
def placements(Q, iq, parent, R0, p0, kind, axis):
    """World rotations (S, nj, 3, 3) and translations (S, nj, 3) of joints 0 .. nj - 1
    (joint 0 the world) for configurations Q (S, nq); joint j > 0 moves with Q[:, iq[j]]
    about or along its unit `axis` after its fixed placement (R0[j], p0[j]) from
    `parent[j]`."""
    S, nj = Q.shape[0], parent.size
    R = np.empty((S, nj, 3, 3))
    p = np.empty((S, nj, 3))
    for s in range(S):
        place(Q[s], iq, parent, R0, p0, kind, axis, R[s], p[s])
    return R, p


@njit(cache=True, inline="always")
def place(q, iq, parent, R0, p0, kind, axis, R, p):
    """`placements` of one configuration q (nq,), written into R (nj, 3, 3), p (nj, 3);
    no allocation (the sphere sampler places one state at a time, millions per search).
    Inlined where compiled code calls it: a compiled call passes each array argument with
    an atomic reference count, about 40 ns an array."""
    for u in range(3):
        p[0, u] = 0.0
        for v in range(3):
            R[0, u, v] = 1.0 if u == v else 0.0
    for j in range(1, parent.size):
        a = parent[j]
        for u in range(3):
            p[j, u] = p[a, u]
            for v in range(3):
                p[j, u] += R[a, u, v] * p0[j, v]
        x, y, z = axis[j, 0], axis[j, 1], axis[j, 2]
        qj = q[iq[j]]
        prismatic = kind[j] == PRISMATIC
        c, sn = (1.0, 0.0) if prismatic else (math.cos(qj), math.sin(qj))
        t = 1.0 - c  # Rodrigues: I + sin K + (1 - cos) K^2, K = [axis]_x
        m00, m01, m02 = c + t * x * x, t * x * y - sn * z, t * x * z + sn * y
        m10, m11, m12 = t * x * y + sn * z, c + t * y * y, t * y * z - sn * x
        m20, m21, m22 = t * x * z - sn * y, t * y * z + sn * x, c + t * z * z
        for u in range(3):  # row u of A = R[a] R0[j], then of A M (A itself if prismatic)
            a0 = R[a, u, 0] * R0[j, 0, 0] + R[a, u, 1] * R0[j, 1, 0] + R[a, u, 2] * R0[j, 2, 0]
            a1 = R[a, u, 0] * R0[j, 0, 1] + R[a, u, 1] * R0[j, 1, 1] + R[a, u, 2] * R0[j, 2, 1]
            a2 = R[a, u, 0] * R0[j, 0, 2] + R[a, u, 1] * R0[j, 1, 2] + R[a, u, 2] * R0[j, 2, 2]
            if prismatic:
                R[j, u, 0], R[j, u, 1], R[j, u, 2] = a0, a1, a2
                p[j, u] += qj * (a0 * x + a1 * y + a2 * z)
            else:
                R[j, u, 0] = a0 * m00 + a1 * m10 + a2 * m20
                R[j, u, 1] = a0 * m01 + a1 * m11 + a2 * m21
                R[j, u, 2] = a0 * m02 + a1 * m12 + a2 * m22


@njit(cache=True, inline="always")
def point(R, p, j, local, m, out, k):
    """out[k] = the world position of local[m] fixed to joint j (one configuration)."""
    for u in range(3):
        out[k, u] = (
            R[j, u, 0] * local[m, 0] + R[j, u, 1] * local[m, 1] + R[j, u, 2] * local[m, 2] + p[j, u]
        )


@njit(cache=True)
def points(R, p, joint, local):
    """World positions (S, k, 3) of points `local` (k, 3) fixed to joints `joint` (k,)."""
    S, k = R.shape[0], joint.size
    out = np.empty((S, k, 3))
    for s in range(S):
        for m in range(k):
            j = joint[m]
            for u in range(3):
                out[s, m, u] = (
                    R[s, j, u, 0] * local[m, 0]
                    + R[s, j, u, 1] * local[m, 1]
                    + R[s, j, u, 2] * local[m, 2]
                    + p[s, j, u]
                )
    return out


@njit(cache=True)
def point_jacobians(Q, joint, local, dof, iq, parent, R0, p0, kind, axis):
    """Positional Jacobians (k, 3, dof) of points local[i] fixed to joint[i] at
    configurations Q[i] (k, nq), with respect to the first `dof` coordinates: the column
    of each ancestor joint a moving coordinate iq[a] < dof is its world axis w_a crossed
    with the point's offset from the joint, w_a x (x - o_a), or w_a itself for a prismatic
    joint. The joints are placed once per run of equal configurations."""
    k, nj = joint.size, parent.size
    J = np.zeros((k, 3, dof))
    R = np.empty((nj, 3, 3))
    p = np.empty((nj, 3))
    x = np.empty(3)
    for i in range(k):
        if i == 0 or np.any(Q[i] != Q[i - 1]):
            place(Q[i], iq, parent, R0, p0, kind, axis, R, p)
        j = joint[i]
        for u in range(3):
            x[u] = R[j, u, 0] * local[i, 0] + R[j, u, 1] * local[i, 1] + R[j, u, 2] * local[i, 2]
            x[u] += p[j, u]
        a = j
        while a > 0:
            c = iq[a]
            if c < dof:
                J[i, 0, c], J[i, 1, c], J[i, 2, c], _, _, _ = joint_column(R, p, kind, axis, a, x)
            a = parent[a]
    return J


@njit(cache=True, inline="always")
def joint_column(R, p, kind, axis, a, x):
    """Joint a's Jacobian column at the world point x, in world coordinates: (linear,
    angular) = (w x (x - o_a), w) for its world axis w and origin o_a, (w, 0) if prismatic."""
    w0 = R[a, 0, 0] * axis[a, 0] + R[a, 0, 1] * axis[a, 1] + R[a, 0, 2] * axis[a, 2]
    w1 = R[a, 1, 0] * axis[a, 0] + R[a, 1, 1] * axis[a, 1] + R[a, 1, 2] * axis[a, 2]
    w2 = R[a, 2, 0] * axis[a, 0] + R[a, 2, 1] * axis[a, 1] + R[a, 2, 2] * axis[a, 2]
    if kind[a] == PRISMATIC:
        return w0, w1, w2, 0.0, 0.0, 0.0
    d0, d1, d2 = x[0] - p[a, 0], x[1] - p[a, 1], x[2] - p[a, 2]
    return w1 * d2 - w2 * d1, w2 * d0 - w0 * d2, w0 * d1 - w1 * d0, w0, w1, w2
