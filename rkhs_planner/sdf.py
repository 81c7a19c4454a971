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
def _local(C, i, R, t_local, o):
    """Point C[i] (world) in object o's frame."""
    x, y, z = C[i, 0], C[i, 1], C[i, 2]
    return (
        x * R[o, 0, 0] + y * R[o, 1, 0] + z * R[o, 2, 0] - t_local[o, 0],
        x * R[o, 0, 1] + y * R[o, 1, 1] + z * R[o, 2, 1] - t_local[o, 1],
        x * R[o, 0, 2] + y * R[o, 1, 2] + z * R[o, 2, 2] - t_local[o, 2],
    )


@njit(cache=True, inline="always")
def _face_gaps(px, py, pz, half, o, code):
    """Gaps (q0, q1, q2) of local point p whose signed distance (`_signed`) is object o's:
    |p| - half for a box; radial and axial gap (third -inf) for a cylinder; |p| - radius
    (others -inf) for a sphere."""
    if code == BOX:
        return abs(px) - half[o, 0], abs(py) - half[o, 1], abs(pz) - half[o, 2]
    if code == CYLINDER:
        return math.sqrt(px * px + py * py) - half[o, 0], abs(pz) - half[o, 2], -np.inf
    return math.sqrt(px * px + py * py + pz * pz) - half[o, 0], -np.inf, -np.inf


@njit(cache=True, inline="always")
def _signed(q0, q1, q2):
    a, b, c = max(q0, 0.0), max(q1, 0.0), max(q2, 0.0)
    return math.sqrt(a * a + b * b + c * c) + min(max(q0, q1, q2), 0.0)


@njit(cache=True, inline="always")
def _unit_gradient(px, py, pz, q0, q1, q2, code):
    """Unit gradient of the signed distance at local point p with gaps q: along the
    clamped gap outside, along the nearest face inside. Where it is not unique (a box's
    centre, a cylinder's axis) one of the candidate directions is taken."""
    o0, o1, o2 = max(q0, 0.0), max(q1, 0.0), max(q2, 0.0)
    if o0 == 0.0 and o1 == 0.0 and o2 == 0.0:  # inside: the nearest face
        if q0 >= q1 and q0 >= q2:
            o0 = 1.0
        elif q1 >= q2:
            o1 = 1.0
        else:
            o2 = 1.0
    if code == BOX:
        gx = o0 if px >= 0.0 else -o0
        gy = o1 if py >= 0.0 else -o1
        gz = o2 if pz >= 0.0 else -o2
    elif code == CYLINDER:
        rho = math.sqrt(px * px + py * py)
        ux, uy = (px / rho, py / rho) if rho > 1e-12 else (1.0, 0.0)
        gx, gy = ux * o0, uy * o0
        gz = o1 if pz >= 0.0 else -o1
    else:
        gx, gy, gz = px, py, pz
    norm = math.sqrt(gx * gx + gy * gy + gz * gz)
    if norm > 1e-12:
        return gx / norm, gy / norm, gz / norm
    return 0.0, 0.0, 1.0


@njit(cache=True, inline="always")
def _box_distance(P, k, R, t_local, half, o):
    """Distance from point P[k] to object o's bounding box."""
    return math.sqrt(_box_distance2(P, k, R, t_local, half, o))


@njit(cache=True, inline="always")
def _box_distance2(P, k, R, t_local, half, o):
    """The square of `_box_distance`, without its root (a comparison with a squared
    radius decides most pairs)."""
    px, py, pz = _local(P, k, R, t_local, o)
    ex, ey, ez = (
        max(abs(px) - half[o, 0], 0.0),
        max(abs(py) - half[o, 1], 0.0),
        max(abs(pz) - half[o, 2], 0.0),
    )
    return ex * ex + ey * ey + ez * ez


@njit(cache=True)
def pair_distances(C, r, sphere, obj, R, t_local, half, code, gradient_below, d, grad, owner):
    """For spheres C (N, 3), radii r (N,) and (sphere, obj) pairs: each sphere's smallest
    signed distance over its pairs into d (N,) (of tied objects the last), that object
    into owner, and where d < gradient_below the world gradient into grad (N, 3). d,
    grad and owner come filled with inf, 0 and -1."""
    for k in range(sphere.size):
        i, o = sphere[k], obj[k]
        px, py, pz = _local(C, i, R, t_local, o)
        q0, q1, q2 = _face_gaps(px, py, pz, half, o, code[o])
        sd = _signed(q0, q1, q2) - r[i]
        if sd <= d[i]:
            d[i] = sd
            owner[i] = o
    for i in range(C.shape[0]):
        o = owner[i]
        if o >= 0 and d[i] < gradient_below:
            px, py, pz = _local(C, i, R, t_local, o)
            q0, q1, q2 = _face_gaps(px, py, pz, half, o, code[o])
            gx, gy, gz = _unit_gradient(px, py, pz, q0, q1, q2, code[o])
            for j in range(3):
                grad[i, j] = R[o, j, 0] * gx + R[o, j, 1] * gy + R[o, j, 2] * gz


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
    for s in range(S):
        for k in range(n_links):
            for o in range(n_obj):
                if _box_distance(L[s], k, R, t_local, half, o) - radius[k] < cutoff:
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
    for s in range(S):
        for k in range(n_links):
            for o in range(n_obj):
                bound = _box_distance(L[s], k, R, t_local, half, o) - radius[k]
                if bound < near:
                    bound = np.inf
                    for m in range(run_start[k], run_start[k] + run_size[k]):
                        px, py, pz = _local(C[s], m, R, t_local, o)
                        q0, q1, q2 = _face_gaps(px, py, pz, half, o, code[o])
                        bound = min(bound, _signed(q0, q1, q2) - r[m])
                out[s, k, o] = bound
    return out


@njit(cache=True)
def pair_bounds(per_link, cell, per_group, group, padding):
    """Lower bounds (S, P) of a checker's pairs, scene pairs first: each scene pair's
    (link, object) cell of `per_link` and each self pair's group of `per_group`, less the
    spheres' padding (once for a scene pair, twice for a self pair). One compiled pass:
    numpy's gather into the column slices took ten times as long."""
    S, n_scene, n_self = per_link.shape[0], cell.size, group.size
    out = np.empty((S, n_scene + n_self))
    for s in range(S):
        for c in range(n_scene):
            out[s, c] = per_link[s, cell[c]] - padding
        for g in range(n_self):
            out[s, n_scene + g] = per_group[s, group[g]] - 2.0 * padding
    return out
