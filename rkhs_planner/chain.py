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


@njit(cache=True)
def place(q, iq, parent, R0, p0, kind, axis, R, p):
    """`placements` of one configuration q (nq,), written into R (nj, 3, 3), p (nj, 3)."""
    A = np.empty((3, 3))
    M = np.empty((3, 3))
    R[0] = np.eye(3)
    p[0] = 0.0
    for j in range(1, parent.size):
        a = parent[j]
        for u in range(3):
            p[j, u] = p[a, u]
            for v in range(3):
                p[j, u] += R[a, u, v] * p0[j, v]
                A[u, v] = (
                    R[a, u, 0] * R0[j, 0, v] + R[a, u, 1] * R0[j, 1, v] + R[a, u, 2] * R0[j, 2, v]
                )
        x, y, z = axis[j, 0], axis[j, 1], axis[j, 2]
        qj = q[iq[j]]
        if kind[j] == PRISMATIC:
            for u in range(3):
                for v in range(3):
                    R[j, u, v] = A[u, v]
                p[j, u] += qj * (A[u, 0] * x + A[u, 1] * y + A[u, 2] * z)
            continue
        c, sn = math.cos(qj), math.sin(qj)
        t = 1.0 - c  # Rodrigues: I + sin K + (1 - cos) K^2, K = [axis]_x
        M[0, 0], M[0, 1], M[0, 2] = c + t * x * x, t * x * y - sn * z, t * x * z + sn * y
        M[1, 0], M[1, 1], M[1, 2] = t * x * y + sn * z, c + t * y * y, t * y * z - sn * x
        M[2, 0], M[2, 1], M[2, 2] = t * x * z - sn * y, t * y * z + sn * x, c + t * z * z
        for u in range(3):
            for v in range(3):
                R[j, u, v] = A[u, 0] * M[0, v] + A[u, 1] * M[1, v] + A[u, 2] * M[2, v]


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
