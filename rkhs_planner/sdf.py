"""Compiled inner loops of the workspace cost and the dense check: sphere-to-primitive
signed distances, the culling that picks which (sphere, object) pairs to measure, the
closest sphere pair between two links, and the sphere lower bounds on mesh distances.

Every iteration measures a few thousand sphere-object pairs at a few dozen sample times;
as numpy array expressions each step costs more in per-call overhead than in arithmetic,
so these loops are compiled with numba (once per machine: the machine code is cached
beside this module).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

BOX, CYLINDER, SPHERE = 0, 1, 2  # primitive codes, in the order of scene.SUPPORTED


@njit(cache=True, inline="always")
def _face_gaps(p, half, code, q):
    """Gaps q (3,) of local point p whose signed distance (`_signed`) is the object's:
    |p| - half for a box; radial and axial gap (third -inf) for a cylinder; |p| - radius
    (others -inf) for a sphere."""
    if code == BOX:
        for i in range(3):
            q[i] = abs(p[i]) - half[i]
    elif code == CYLINDER:
        q[0] = math.sqrt(p[0] * p[0] + p[1] * p[1]) - half[0]
        q[1] = abs(p[2]) - half[2]
        q[2] = -np.inf
    else:
        q[0] = math.sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]) - half[0]
        q[1] = -np.inf
        q[2] = -np.inf


@njit(cache=True, inline="always")
def _signed(q):
    outside = 0.0
    for i in range(3):
        if q[i] > 0.0:
            outside += q[i] * q[i]
    return math.sqrt(outside) + min(max(q[0], q[1], q[2]), 0.0)


@njit(cache=True, inline="always")
def _local(C, i, R, t_local, o, p):
    for j in range(3):
        p[j] = C[i, 0] * R[o, 0, j] + C[i, 1] * R[o, 1, j] + C[i, 2] * R[o, 2, j] - t_local[o, j]


@njit(cache=True, inline="always")
def _unit_gradient(p, q, code, g):
    """Unit gradient g (3,) of the signed distance at local point p with gaps q: along the
    clamped gap outside, along the nearest face inside. Where it is not unique (a box's
    centre, a cylinder's axis) one of the candidate directions is taken."""
    o0, o1, o2 = max(q[0], 0.0), max(q[1], 0.0), max(q[2], 0.0)
    if o0 == 0.0 and o1 == 0.0 and o2 == 0.0:  # inside: the nearest face
        if q[0] >= q[1] and q[0] >= q[2]:
            o0 = 1.0
        elif q[1] >= q[2]:
            o1 = 1.0
        else:
            o2 = 1.0
    if code == BOX:
        g[0] = o0 if p[0] >= 0.0 else -o0
        g[1] = o1 if p[1] >= 0.0 else -o1
        g[2] = o2 if p[2] >= 0.0 else -o2
    elif code == CYLINDER:
        rho = math.sqrt(p[0] * p[0] + p[1] * p[1])
        ux, uy = (p[0] / rho, p[1] / rho) if rho > 1e-12 else (1.0, 0.0)
        g[0], g[1] = ux * o0, uy * o0
        g[2] = o1 if p[2] >= 0.0 else -o1
    else:
        g[0], g[1], g[2] = p[0], p[1], p[2]
    norm = math.sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2])
    if norm > 1e-12:
        g[0], g[1], g[2] = g[0] / norm, g[1] / norm, g[2] / norm
    else:
        g[0], g[1], g[2] = 0.0, 0.0, 1.0


@njit(cache=True)
def pair_distances(C, r, sphere, obj, R, t_local, half, code, gradient_below, d, grad, owner):
    """For spheres C (N, 3), radii r (N,) and (sphere, obj) pairs: each sphere's smallest
    signed distance over its pairs into d (N,) (of tied objects the last), that object
    into owner, and where d < gradient_below the world gradient into grad (N, 3). d,
    grad and owner come filled with inf, 0 and -1."""
    p, q, g = np.empty(3), np.empty(3), np.empty(3)
    for k in range(sphere.size):
        i, o = sphere[k], obj[k]
        _local(C, i, R, t_local, o, p)
        _face_gaps(p, half[o], code[o], q)
        sd = _signed(q) - r[i]
        if sd <= d[i]:
            d[i] = sd
            owner[i] = o
    for i in range(C.shape[0]):
        o = owner[i]
        if o >= 0 and d[i] < gradient_below:
            _local(C, i, R, t_local, o, p)
            _face_gaps(p, half[o], code[o], q)
            _unit_gradient(p, q, code[o], g)
            for j in range(3):
                grad[i, j] = R[o, j, 0] * g[0] + R[o, j, 1] * g[1] + R[o, j, 2] * g[2]


@njit(cache=True)
def near_pairs(L, radius, run_start, run_size, keep, M, R, t_local, half, cutoff):
    """(sphere, object) pairs, spheres indexed into a flattened (S, M) sphere array, whose
    link's ball (centres L (S, links, 3), radii `radius`) is within `cutoff` of the
    object's bounding box; link k holds spheres run_start[k] .. + run_size[k], of which
    only those with keep[m] count. Ordered by sample, link, object, sphere."""
    S, n_links = L.shape[0], L.shape[1]
    n_obj = R.shape[0]
    near = np.zeros((S, n_links, n_obj), dtype=np.bool_)
    kept = np.zeros(n_links, dtype=np.int64)
    for k in range(n_links):
        for m in range(run_start[k], run_start[k] + run_size[k]):
            kept[k] += keep[m]
    count = 0
    p = np.empty(3)
    for s in range(S):
        for k in range(n_links):
            for o in range(n_obj):
                gap = 0.0
                for j in range(3):
                    p[j] = (
                        L[s, k, 0] * R[o, 0, j]
                        + L[s, k, 1] * R[o, 1, j]
                        + L[s, k, 2] * R[o, 2, j]
                        - t_local[o, j]
                    )
                    e = abs(p[j]) - half[o, j]
                    if e > 0.0:
                        gap += e * e
                if math.sqrt(gap) - radius[k] < cutoff:
                    near[s, k, o] = True
                    count += kept[k]
    sphere = np.empty(count, dtype=np.int64)
    obj = np.empty(count, dtype=np.int64)
    n = 0
    for s in range(S):
        for k in range(n_links):
            for o in range(n_obj):
                if near[s, k, o]:
                    for m in range(run_start[k], run_start[k] + run_size[k]):
                        if keep[m]:
                            sphere[n] = s * M + m
                            obj[n] = o
                            n += 1
    return sphere, obj


@njit(cache=True)
def self_distances(C, r, L, radius, a, b, ia, ib, start, cutoff):
    """Per sample and link pair (a[g], b[g]): a lower bound on the pair's distance (S, P),
    the distance of the two links' balls (centres L, radii `radius`), and where that is
    below `cutoff`, the gap of the closest of the group's sphere pairs (ia, ib), groups
    beginning at `start`, with its unit direction from the second sphere to the first
    (S, P, 3) and the pair's index (S, P; -1 where not measured; of tied pairs the
    first)."""
    S, P = C.shape[0], a.size
    gap = np.empty((S, P))
    direction = np.zeros((S, P, 3))
    best = np.full((S, P), -1, dtype=np.int64)
    for s in range(S):
        for g in range(P):
            ka, kb = a[g], b[g]
            dx = L[s, ka, 0] - L[s, kb, 0]
            dy = L[s, ka, 1] - L[s, kb, 1]
            dz = L[s, ka, 2] - L[s, kb, 2]
            bound = math.sqrt(dx * dx + dy * dy + dz * dz) - radius[ka] - radius[kb]
            if bound >= cutoff:
                gap[s, g] = bound
                continue
            stop = start[g + 1] if g + 1 < start.size else ia.size
            low, arg = np.inf, start[g]
            for n in range(start[g], stop):
                i, j = ia[n], ib[n]
                dx = C[s, i, 0] - C[s, j, 0]
                dy = C[s, i, 1] - C[s, j, 1]
                dz = C[s, i, 2] - C[s, j, 2]
                value = math.sqrt(dx * dx + dy * dy + dz * dz) - r[i] - r[j]
                if value < low:
                    low, arg = value, n
            i, j = ia[arg], ib[arg]
            length = max(low + r[i] + r[j], 1e-12)
            for u in range(3):
                direction[s, g, u] = (C[s, i, u] - C[s, j, u]) / length
            gap[s, g], best[s, g] = low, arg
    return gap, direction, best


@njit(cache=True)
def link_bounds(C, r, L, radius, run_start, run_size, R, t_local, half, code, near):
    """Lower bounds (S, links, objects) on each link's distance to each object: the
    distance of the link's ball (centres L, radii `radius`) to the object's bounding box,
    and where that is below `near`, the smallest signed distance of the link's own spheres
    (centres C (S, M, 3), radii r) to the object itself."""
    S, n_links, n_obj = L.shape[0], L.shape[1], R.shape[0]
    out = np.empty((S, n_links, n_obj))
    p, q = np.empty(3), np.empty(3)
    for s in range(S):
        for k in range(n_links):
            for o in range(n_obj):
                gap = 0.0
                for j in range(3):
                    e = (
                        abs(
                            L[s, k, 0] * R[o, 0, j]
                            + L[s, k, 1] * R[o, 1, j]
                            + L[s, k, 2] * R[o, 2, j]
                            - t_local[o, j]
                        )
                        - half[o, j]
                    )
                    if e > 0.0:
                        gap += e * e
                bound = math.sqrt(gap) - radius[k]
                if bound < near:
                    bound = np.inf
                    for m in range(run_start[k], run_start[k] + run_size[k]):
                        _local(C[s], m, R, t_local, o, p)
                        _face_gaps(p, half[o], code[o], q)
                        bound = min(bound, _signed(q) - r[m])
                out[s, k, o] = bound
    return out
