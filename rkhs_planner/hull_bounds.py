"""Compiled lower bounds on convex distances, many pairs in one call (GJK's dual bound).

The certificate's middle level bounds a pair's mesh distance by its convex stand-ins'
(`CollisionModel.hull_shapes`: the meshes' convex hulls, primitives as they are). coal
answers one pair per Python call, about 15 microseconds with the placement; the certificate
asks for hundreds per check. Here GJK runs compiled over a batch of (state, pair) entries.

What it returns is a lower bound whatever GJK's convergence: for any direction v, the
support point w of the Minkowski difference A - B against v minimizes x . v over it, so
(w . v) / |v| <= min |x| = dist(A, B). GJK only steers v toward the closest point, until
the bound is within a tolerance (settings.HULL_TOLERANCE, HULL_RELATIVE) of the distance
of its simplex (an upper bound); rounding, an early stop or a degenerate simplex can make
the bound looser, never larger than the distance. Shapes it cannot take (anything but
convex vertex sets, boxes, spheres, cylinders and capsules) are marked, and coal answers
for them.
"""

from __future__ import annotations

import math

import coal
import numpy as np
from numba import njit

from .chain import place

POINTS, BOX, SPHERE, CYLINDER, CAPSULE, OTHER = 0, 1, 2, 3, 4, -1


def shape_arrays(shapes) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(kind (G,), parameters (G, 2), first vertex and vertex count (G, 2), vertices (V, 3))
    of coal shapes for `lower_bounds`: a box's half sides are its first vertex row."""
    kind = np.full(len(shapes), OTHER, np.int64)
    param = np.zeros((len(shapes), 2))
    span = np.zeros((len(shapes), 2), np.int64)
    vertices = [np.zeros((0, 3))]
    count = 0
    for g, shape in enumerate(shapes):
        local = None
        if isinstance(shape, coal.ConvexBase):
            kind[g], local = POINTS, np.asarray(shape.points(), dtype=float)
        elif isinstance(shape, coal.Box):
            kind[g], local = BOX, np.asarray(shape.halfSide, dtype=float)[None]
        elif isinstance(shape, coal.Sphere):
            kind[g], param[g, 0] = SPHERE, shape.radius
        elif isinstance(shape, coal.Cylinder):
            kind[g], param[g] = CYLINDER, (shape.radius, shape.halfLength)
        elif isinstance(shape, coal.Capsule):
            kind[g], param[g] = CAPSULE, (shape.radius, shape.halfLength)
        if local is not None:
            span[g] = count, len(local)
            vertices.append(local)
            count += len(local)
    return kind, param, span, np.ascontiguousarray(np.concatenate(vertices))


@njit(cache=True)
def _support(kind, param, span, vertices, R, p, dx, dy, dz, out):
    """out (3,) = the point of shape (kind, param, span) placed at (R, p) farthest along the
    world direction (dx, dy, dz)."""
    lx = R[0, 0] * dx + R[1, 0] * dy + R[2, 0] * dz
    ly = R[0, 1] * dx + R[1, 1] * dy + R[2, 1] * dz
    lz = R[0, 2] * dx + R[1, 2] * dy + R[2, 2] * dz
    sx = sy = sz = 0.0
    if kind == POINTS:
        first, n = span[0], span[1]
        best, k = -np.inf, first
        for i in range(first, first + n):
            s = vertices[i, 0] * lx + vertices[i, 1] * ly + vertices[i, 2] * lz
            if s > best:
                best, k = s, i
        sx, sy, sz = vertices[k, 0], vertices[k, 1], vertices[k, 2]
    elif kind == BOX:
        h = vertices[span[0]]
        sx = h[0] if lx >= 0.0 else -h[0]
        sy = h[1] if ly >= 0.0 else -h[1]
        sz = h[2] if lz >= 0.0 else -h[2]
    elif kind == SPHERE or kind == CAPSULE:
        n = math.sqrt(lx * lx + ly * ly + lz * lz)
        r = param[0]
        if n > 0.0:
            sx, sy, sz = r * lx / n, r * ly / n, r * lz / n
        if kind == CAPSULE:
            sz += param[1] if lz >= 0.0 else -param[1]
    elif kind == CYLINDER:
        rho = math.sqrt(lx * lx + ly * ly)
        r = param[0]
        if rho > 0.0:
            sx, sy = r * lx / rho, r * ly / rho
        sz = param[1] if lz >= 0.0 else -param[1]
    for u in range(3):
        out[u] = R[u, 0] * sx + R[u, 1] * sy + R[u, 2] * sz + p[u]


@njit(cache=True)
def _segment(W, i, j, v):
    """The point of segment W[i]-W[j] nearest the origin into v; the kept vertices are
    moved to W's first rows; returns how many (1 or 2)."""
    ax, ay, az = W[i, 0], W[i, 1], W[i, 2]
    bx, by, bz = W[j, 0], W[j, 1], W[j, 2]
    ex, ey, ez = bx - ax, by - ay, bz - az
    den = ex * ex + ey * ey + ez * ez
    t = -(ax * ex + ay * ey + az * ez) / den if den > 0.0 else 0.0
    if t <= 0.0:
        W[0, 0], W[0, 1], W[0, 2] = ax, ay, az
        v[0], v[1], v[2] = ax, ay, az
        return 1
    if t >= 1.0:
        W[0, 0], W[0, 1], W[0, 2] = bx, by, bz
        v[0], v[1], v[2] = bx, by, bz
        return 1
    W[0, 0], W[0, 1], W[0, 2] = ax, ay, az
    W[1, 0], W[1, 1], W[1, 2] = bx, by, bz
    v[0], v[1], v[2] = ax + t * ex, ay + t * ey, az + t * ez
    return 2


@njit(cache=True)
def _triangle(W, v):
    """The point of triangle W[:3] nearest the origin into v, W reduced to the vertices
    that hold it (Ericson, Real-Time Collision Detection 5.1.5, the query point at the
    origin); returns their number, -1 for a degenerate triangle."""
    ax, ay, az = W[0, 0], W[0, 1], W[0, 2]
    bx, by, bz = W[1, 0], W[1, 1], W[1, 2]
    cx, cy, cz = W[2, 0], W[2, 1], W[2, 2]
    abx, aby, abz = bx - ax, by - ay, bz - az
    acx, acy, acz = cx - ax, cy - ay, cz - az
    d1 = -(abx * ax + aby * ay + abz * az)
    d2 = -(acx * ax + acy * ay + acz * az)
    d3 = -(abx * bx + aby * by + abz * bz)
    d4 = -(acx * bx + acy * by + acz * bz)
    d5 = -(abx * cx + aby * cy + abz * cz)
    d6 = -(acx * cx + acy * cy + acz * cz)
    va, vb, vc = d3 * d6 - d5 * d4, d5 * d2 - d1 * d6, d1 * d4 - d3 * d2
    i = j = -1  # the vertex or edge region holding the point, if not the face
    if d1 <= 0.0 and d2 <= 0.0:
        i = j = 0
    elif d3 >= 0.0 and d4 <= d3:
        i = j = 1
    elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
        i, j = 0, 1
    elif d6 >= 0.0 and d5 <= d6:
        i = j = 2
    elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
        i, j = 0, 2
    elif va <= 0.0 and (d4 - d3) >= 0.0 and (d5 - d6) >= 0.0:
        i, j = 1, 2
    if i >= 0:
        return _segment(W, i, j, v)
    den = va + vb + vc
    if not den > 0.0:
        return -1
    s, t = vb / den, vc / den
    v[0] = ax + s * abx + t * acx
    v[1] = ay + s * aby + t * acy
    v[2] = az + s * abz + t * acz
    return 3


@njit(cache=True)
def _closest(W, n, v, face, keep, point):
    """Reduce the simplex W[:n] to the smallest subset whose hull holds its point nearest
    the origin, written into v; returns the new size (0: the origin is inside, overlap;
    -1: a degenerate simplex, stop). face, keep (3, 3) and point (3,) are scratch."""
    if n == 1:
        v[0], v[1], v[2] = W[0, 0], W[0, 1], W[0, 2]
        return 1
    if n == 2:
        return _segment(W, 0, 1, v)
    if n == 3:
        return _triangle(W, v)
    best, size, inside = np.inf, 0, True
    for skip in range(4):
        k = 0
        for i in range(4):
            if i != skip:
                face[k, 0], face[k, 1], face[k, 2] = W[i, 0], W[i, 1], W[i, 2]
                k += 1
        ux, uy, uz = face[1, 0] - face[0, 0], face[1, 1] - face[0, 1], face[1, 2] - face[0, 2]
        wx, wy, wz = face[2, 0] - face[0, 0], face[2, 1] - face[0, 1], face[2, 2] - face[0, 2]
        nx, ny, nz = uy * wz - uz * wy, uz * wx - ux * wz, ux * wy - uy * wx
        origin_side = -(face[0, 0] * nx + face[0, 1] * ny + face[0, 2] * nz)
        opposite_side = (
            (W[skip, 0] - face[0, 0]) * nx
            + (W[skip, 1] - face[0, 1]) * ny
            + (W[skip, 2] - face[0, 2]) * nz
        )
        if origin_side * opposite_side >= 0.0 and opposite_side != 0.0:
            continue  # the origin is on the opposite vertex's side of this face
        inside = False
        m = _triangle(face, point)
        if m > 0:
            d = point[0] * point[0] + point[1] * point[1] + point[2] * point[2]
            if d < best:
                best, size = d, m
                _copy_rows(face, keep, m)
                v[0], v[1], v[2] = point[0], point[1], point[2]
    if inside:
        return 0
    if size <= 0:
        return -1
    _copy_rows(keep, W, size)
    return size


@njit(cache=True, inline="always")
def _copy_rows(source, target, rows):
    """target[:rows] = source[:rows] for (k, 3) arrays, as a plain loop (cheaper to compile
    than a slice assignment)."""
    for r in range(rows):
        target[r, 0], target[r, 1], target[r, 2] = source[r, 0], source[r, 1], source[r, 2]


@njit(cache=True, inline="always")
def pair_lower_bound(ka, pa, sa, Ra, ta, kb, pb, sb, Rb, tb, vertices, scratch, stop):
    """A lower bound on the distance between two placed convex shapes (m); at most 0 where
    they may touch (see the module). scratch (14, 3): the simplex and `_closest`'s; stop:
    (tolerance (m), relative tolerance, iterations), settings.HULL_*."""
    tolerance, relative, iterations = stop
    W, face, keep = scratch[0:4], scratch[4:7], scratch[7:10]
    v, point, sA, sB = scratch[10], scratch[11], scratch[12], scratch[13]
    v[0], v[1], v[2] = ta[0] - tb[0], ta[1] - tb[1], ta[2] - tb[2]
    if v[0] == 0.0 and v[1] == 0.0 and v[2] == 0.0:
        v[0] = 1.0
    lower, n = -np.inf, 0
    for _ in range(iterations):
        norm = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        if norm <= 0.0:
            return min(lower, 0.0)
        _support(ka, pa, sa, vertices, Ra, ta, -v[0], -v[1], -v[2], sA)
        _support(kb, pb, sb, vertices, Rb, tb, v[0], v[1], v[2], sB)
        wx, wy, wz = sA[0] - sB[0], sA[1] - sB[1], sA[2] - sB[2]
        lower = max(lower, (wx * v[0] + wy * v[1] + wz * v[2]) / norm)
        if n and norm - lower <= max(tolerance, relative * norm):
            break  # (the first v, between origins, bounds nothing)
        for i in range(n):
            if W[i, 0] == wx and W[i, 1] == wy and W[i, 2] == wz:
                return lower  # no new support point: GJK has stalled
        W[n, 0], W[n, 1], W[n, 2] = wx, wy, wz
        n = _closest(W, n + 1, v, face, keep, point)
        if n <= 0:
            return min(lower, 0.0) if n == 0 else lower
    return lower


@njit(cache=True)
def lower_bounds(
    Q, fixed, state, pair, chain_arrays, geometry_joint, geometry_R, geometry_p, scene_R,
    scene_p, pair_a, pair_b, kind, param, span, vertices, stop,
):  # fmt: skip
    """Lower bounds (E,) for entries (state[e], pair[e]), in state order for speed: the
    pair's two shapes where arm configuration Q[state[e]] (the held joints at `fixed`)
    puts them, a robot geometry g on joint geometry_joint[g] at (geometry_R[g],
    geometry_p[g]) from it, a scene object o = g - n_robot at (scene_R[o], scene_p[o]);
    NaN where a shape is not one this module takes (coal answers). `chain_arrays`:
    `Robot._chain`, for `chain.place`; `stop`: GJK's (`pair_lower_bound`). The per-entry
    helpers are inlined (a compiled call counts a reference to each array it passes);
    GJK's support and simplex steps are not: inlined as well, they saved a little per
    entry (within this machine's noise) for 23 s more of compiling on a fresh machine."""
    iq, parent, R0, p0, joint_kind, axis = chain_arrays
    n_robot, dof = geometry_joint.size, Q.shape[1]
    q = np.empty(dof + fixed.size)
    q[dof:] = fixed
    R, p = np.empty((parent.size, 3, 3)), np.empty((parent.size, 3))
    Ra, ta, Rb, tb = np.empty((3, 3)), np.empty(3), np.empty((3, 3)), np.empty(3)
    scratch = np.empty((14, 3))
    out = np.empty(state.size)
    last = -1
    for e in range(state.size):
        a, b = pair_a[pair[e]], pair_b[pair[e]]
        if kind[a] == OTHER or kind[b] == OTHER:
            out[e] = np.nan
            continue
        if state[e] != last:
            last = state[e]
            q[:dof] = Q[last]
            place(q, iq, parent, R0, p0, joint_kind, axis, R, p)
        _on_joint(R, p, geometry_joint[a], geometry_R[a], geometry_p[a], Ra, ta)
        if b < n_robot:
            _on_joint(R, p, geometry_joint[b], geometry_R[b], geometry_p[b], Rb, tb)
        else:
            o = b - n_robot
            _copy_rows(scene_R[o], Rb, 3)
            tb[0], tb[1], tb[2] = scene_p[o, 0], scene_p[o, 1], scene_p[o, 2]
        out[e] = pair_lower_bound(
            kind[a], param[a], span[a], Ra, ta, kind[b], param[b], span[b], Rb, tb, vertices,
            scratch, stop,
        )  # fmt: skip
    return out


@njit(cache=True, inline="always")
def _on_joint(R, p, joint, local_R, local_p, out_R, out_p):
    """out = the placement of joint `joint` (R[joint], p[joint]) times (local_R, local_p)."""
    for u in range(3):
        out_p[u] = p[joint, u]
        for v in range(3):
            out_p[u] += R[joint, u, v] * local_p[v]
            out_R[u, v] = (
                R[joint, u, 0] * local_R[0, v]
                + R[joint, u, 1] * local_R[1, v]
                + R[joint, u, 2] * local_R[2, v]
            )
