"""The workspace cost c(d) of a signed distance and the max reduce over trajectory sections."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from numba import njit, vectorize

from . import chain, sdf
from .arrays import scatter_add


@vectorize(["float64(float64, float64)"], cache=True)
def _hinge_cost(d, eps):
    if d < 0.0:
        return -d + 0.5 * eps
    return (d - eps) ** 2 / (2.0 * eps) if d < eps else 0.0


@vectorize(["float64(float64, float64)"], cache=True)
def _hinge_slope(d, eps):
    if d < 0.0:
        return -1.0
    return (d - eps) / eps if d < eps else 0.0


def hinge(d: np.ndarray, eps) -> tuple[np.ndarray, np.ndarray]:
    """CHOMP's smooth hinge and its derivative dc/dd (elementwise, eps broadcast to d).

    c = -d + eps/2 inside (d < 0), (d - eps)^2 / (2 eps) within the margin, 0 beyond eps.
    """
    return _hinge_cost(d, eps), _hinge_slope(d, eps)


@dataclass(frozen=True)
class MaxPoints:
    """The max reduce: in each of N_x sections of the sample times, the (time, body point)
    pair of largest cost, if that cost is positive. Indices into a (S, M) cost array."""

    sample: np.ndarray  # (k,) index of the time sample
    body: np.ndarray  # (k,) index of the body point
    cost: np.ndarray  # (k,)


def max_points(cost: np.ndarray, n_sections: int) -> MaxPoints:
    """One max-violation point per section of the time samples (rows of `cost`)."""
    edges = _section_edges(cost.shape[0], n_sections)
    sample, body, value = _section_maxima(np.ascontiguousarray(cost, dtype=float), edges)
    keep = value > 0.0
    return MaxPoints(sample[keep], body[keep], value[keep])


@lru_cache(maxsize=64)
def _section_edges(S: int, n_sections: int) -> np.ndarray:
    """The first row of each of the sections of S rows, and S (read-only; made once per
    sample count: a run evaluates the same samples every iteration)."""
    edges = np.linspace(0, S, min(n_sections, S) + 1).round().astype(np.int64)
    edges.flags.writeable = False
    return edges


@njit(cache=True)
def _section_maxima(cost, edges):
    """Row, column and value of the largest entry (the first of ties) of each block of rows
    edges[i] .. edges[i + 1] - 1."""
    n = edges.size - 1
    sample, body, value = np.zeros(n, np.int64), np.zeros(n, np.int64), np.full(n, -np.inf)
    for i in range(n):
        for s in range(edges[i], edges[i + 1]):
            for m in range(cost.shape[1]):
                if cost[s, m] > value[i]:
                    sample[i], body[i], value[i] = s, m, cost[s, m]
    return sample, body, value


@dataclass(frozen=True)
class CostSamples:
    """The workspace cost of every body term at S sample times.

    Columns are the body spheres against the scene (M of them), then one column per pair
    of links that may collide with each other, holding that pair's closest two spheres
    (the max reduce only ever needs the closest). Term (s, k) is a signed distance between
    sphere `first[s, k]` and the scene (`second[s, k] == -1`) or sphere `second[s, k]`;
    `direction` is its gradient with respect to the first sphere's centre (the second
    sphere's is the negative).
    """

    t: np.ndarray  # (S,)
    distance: np.ndarray  # (S, K) signed distance, endpoint tolerance added
    cost: np.ndarray  # (S, K)
    dcost: np.ndarray  # (S, K) dc/dd
    direction: np.ndarray  # (S, K, 3)
    first: np.ndarray  # (S, K)
    second: np.ndarray  # (S, K)

    @property
    def clear(self) -> bool:
        """No sphere penetrates the scene or another link (beyond the endpoint tolerance)."""
        return bool(self.distance.min(initial=np.inf) >= 0.0)


class WorkspaceCost:
    """c(x(xi(t), u)) for all body terms of one problem: the hinge on sphere distances.

    The margin epsilon ramps down to 1 mm over `ramp` of normalized time near start and
    goal, so tight goals stay reachable; and where the sphere model (which over-covers the
    meshes) already penetrates at an endpoint, that much penetration is tolerated there,
    fading out over the same ramp.
    """

    def __init__(
        self, robot, scene, start, goal, margin: float, ramp: float, tolerate_goal: bool = True
    ):
        """`tolerate_goal` False: no penetration is tolerated at the goal (a goal set's end
        can move out of it)."""
        self.robot, self.scene = robot, scene
        self.margin, self.ramp = margin, ramp
        self.moving = robot.spheres.joint > 0  # base spheres move with no joint
        ends = np.stack([start, goal])
        d_ends = self._distances(robot.joint_placements(ends))[0]
        self.tolerated = np.maximum(-d_ends, 0.0)  # (2, K)
        if not tolerate_goal:
            self.tolerated[1] = 0.0
        # how far the body spheres are from the scene at start and goal (m)
        self.end_clearance = d_ends[:, : len(robot.spheres)].min(axis=1, initial=np.inf)

    def _distances(self, placements):
        """Distances, directions, first and second sphere of every term: (S, K) arrays, in
        one compiled call (`_workspace_terms`)."""
        R, p = placements
        return _workspace_terms(R, p, *self._arrays)

    @cached_property
    def _arrays(self) -> tuple:
        """`_workspace_terms`' arguments after the joint placements: the spheres, the link
        balls and runs, which spheres move, the scene's primitives, the margin and the self
        pairs."""
        robot, spheres = self.robot, self.robot.spheres
        joint, centre, radius = robot.link_balls
        start, size = robot.sphere_runs
        ia, ib, group = robot.self_sphere_pairs
        a, b = robot._self_links
        return (
            np.asarray(spheres.joint, dtype=np.int64),
            np.asarray(spheres.center, dtype=float),
            np.ascontiguousarray(spheres.radius, dtype=float),
            np.asarray(joint, dtype=np.int64),
            np.asarray(centre, dtype=float),
            np.ascontiguousarray(radius, dtype=float),
            start,
            size,
            self.moving,
            *self.scene.primitive_arrays,
            float(self.margin),
            a,
            b,
            ia,
            ib,
            group,
        )

    def evaluate(self, t: np.ndarray, placements) -> CostSamples:
        """Costs at times t from the joint placements there."""
        d, direction, first, second = self._distances(placements)
        t = np.ascontiguousarray(t, dtype=float)
        d, cost, dcost = _ramped_hinge(
            d, t, self.tolerated[0], self.tolerated[1], max(self.ramp, 1e-9), self.margin
        )
        return CostSamples(t, d, cost, dcost, direction, first, second)

    def gradient(self, samples: CostSamples, s: int, terms, q: np.ndarray) -> np.ndarray:
        """Joint-space gradient sum_k dc_k J_k^T grad d_k of the terms at sample s."""
        terms = np.atleast_1d(terms)
        return self.gradients(samples, np.full(terms.size, s), terms, q[None]).sum(axis=0)

    def gradients(
        self, samples: CostSamples, rows: np.ndarray, terms: np.ndarray, Q: np.ndarray
    ) -> np.ndarray:
        """Joint-space gradients dc J^T grad d (k, D) of term terms[i] at sample rows[i],
        where the arm is at Q[i] (Q may hold a single configuration for all)."""
        a, b = samples.first[rows, terms], samples.second[rows, terms]
        w = samples.dcost[rows, terms, None] * samples.direction[rows, terms]  # (k, 3)
        other = np.flatnonzero(b >= 0)  # self terms: the second sphere moves the other way
        at = Q if Q.shape[0] == rows.size else np.broadcast_to(Q, (rows.size, Q.shape[-1]))
        if other.size:
            at, a = np.concatenate([at, at[other]]), np.concatenate([a, b[other]])
        J = self.robot.sphere_jacobians_at(at, a)
        g = np.einsum("kij,ki->kj", J[: rows.size], w)
        if other.size:
            g[other] -= np.einsum("kij,ki->kj", J[rows.size :], w[other])  # `other` is unique
        return g


@njit(cache=True)
def _workspace_terms(
    R, p, sj, sc, sr, bj, bc, br, run_start, run_size, keep, oR, t_local, half, code, margin,
    a, b, ia, ib, group,
):  # fmt: skip
    """`WorkspaceCost._distances` from the joint placements (R, p), compiled: the sphere
    centres and link balls (`chain.points`), the (sphere, object) pairs whose link's ball
    is within the margin of the object's box (`sdf.near_pairs`), each sphere's nearest
    object with its gradient below the margin (`sdf.pair_distances`), the self pairs
    (`sdf.self_distances`), as the (S, K) term arrays of `_terms`."""
    C = chain.points(R, p, sj, sc)
    L = chain.points(R, p, bj, bc)
    S, M = C.shape[0], C.shape[1]
    sphere, obj = sdf.near_pairs(L, br, run_start, run_size, keep, M, oR, t_local, half, margin)
    r = np.empty(S * M)
    for s in range(S):
        r[s * M : (s + 1) * M] = sr
    d, grad = np.full(S * M, np.inf), np.zeros((S * M, 3))
    owner = np.full(S * M, -1, dtype=np.int64)
    sdf.pair_distances(
        C.reshape(S * M, 3), r, sphere, obj, oR, t_local, half, code, margin, d, grad, owner
    )
    gap, n_self, pair = sdf.self_distances(C, sr, L, br, a, b, ia, ib, group, margin)
    return _terms(d.reshape(S, M), grad.reshape(S, M, 3), gap, n_self, pair, ia, ib)


@njit(cache=True)
def _terms(d_scene, n_scene, gap, n_self, pair, ia, ib):
    """The (S, K) term arrays of `WorkspaceCost._distances`: the M sphere-scene columns,
    then one per self link pair, +inf (first 0, second -1) where only its balls were
    measured."""
    S, M = d_scene.shape
    K = M + gap.shape[1]
    d, direction = np.empty((S, K)), np.empty((S, K, 3))
    first, second = np.empty((S, K), np.int64), np.empty((S, K), np.int64)
    for s in range(S):
        for k in range(K):
            if k < M:
                d[s, k], first[s, k], second[s, k] = d_scene[s, k], k, -1
                for u in range(3):
                    direction[s, k, u] = n_scene[s, k, u]
                continue
            p = pair[s, k - M]
            if p >= 0:
                d[s, k], first[s, k], second[s, k] = gap[s, k - M], ia[p], ib[p]
            else:
                d[s, k], first[s, k], second[s, k] = np.inf, 0, -1
            for u in range(3):
                direction[s, k, u] = n_self[s, k - M, u]
    return d, direction, first, second


@njit(cache=True)
def _ramped_hinge(d, t, tolerated_start, tolerated_goal, ramp, margin):
    """`WorkspaceCost.evaluate` on the distances d (S, K) at times t: the penetration
    tolerated at the nearer end added, fading over `ramp`, and the hinge (`hinge`) with the
    margin ramped down to 1 mm at the ends; (distance, cost, dc/dd)."""
    S, K = d.shape
    out, cost, slope = np.empty((S, K)), np.empty((S, K)), np.empty((S, K))
    for s in range(S):
        r = min(max(min(t[s], 1.0 - t[s]) / ramp, 0.0), 1.0)
        eps = max(r * margin, 1e-3)
        tolerated = tolerated_start if t[s] < 0.5 else tolerated_goal
        for k in range(K):
            x = d[s, k] + (1.0 - r) * tolerated[k]
            out[s, k] = x
            if x < 0.0:
                cost[s, k], slope[s, k] = -x + 0.5 * eps, -1.0
            elif x < eps:
                cost[s, k], slope[s, k] = (x - eps) ** 2 / (2.0 * eps), (x - eps) / eps
            else:
                cost[s, k], slope[s, k] = 0.0, 0.0
    return out, cost, slope


def path_cost(workspace: WorkspaceCost, trajectory, n: int = 100) -> float:
    """The arc-length path integral int_0^1 sum_u c(x(xi(t), u)) |xi'(t)| dt on n uniform
    samples (trapezoid rule), with the workspace cost's full margin everywhere: the common
    obstacle metric for comparing parameterizations and cost functionals."""
    t = np.linspace(0.0, 1.0, n)
    placements = workspace.robot.joint_placements(trajectory(t))
    d = workspace._distances(placements)[0]
    cost, _ = hinge(d, workspace.margin)
    speed = np.linalg.norm(trajectory(t, 1), axis=1)
    return float(np.trapezoid(cost.sum(axis=1) * speed, t))


def gauss_legendre(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Legendre abscissas and weights mapped from [-1, 1] to [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(n)
    return 0.5 * (x + 1.0), 0.5 * w


def quadrature_gradient(
    workspace: WorkspaceCost,
    samples: CostSamples,
    rows: np.ndarray,
    Q: np.ndarray,
    weights: np.ndarray,
    speed: np.ndarray,
) -> np.ndarray:
    """The gradient of the quadrature cost sum_i w_i c(xi(t_i)) |xi'(t_i)| (the paper's
    appendix: the arc-length integral on Gauss-Legendre nodes t_i, `gauss_legendre`) at
    the nodes `rows` of the samples, where the arm is at Q (len(rows), D) and moves at
    `speed` |xi'(t_i)|: w_i |xi'(t_i)| sum_k dc_k J_k^T grad d_k, (len(rows), D).

    The speed weight is frozen, a deliberate approximation. Its own derivative,
    w_i c_i xi'(t_i) / |xi'(t_i)|, reaches the trajectory through d/dt' K(., t_i), the
    derivative of a kernel section, and a kernel trajectory holds only sections K(., t) a:
    the paper's functional gradient (its eq. funccost) is a sum of J^T grad c K(t, .) over
    the points the cost depends on, each weight taken as given. CHOMP's `chomp_gradient`,
    on waypoints, does differentiate the weight.
    """
    out = np.zeros((rows.size, Q.shape[1]))
    for k, s in enumerate(rows):
        terms = np.flatnonzero(samples.cost[s] > 0)
        if terms.size:
            out[k] = weights[k] * speed[k] * workspace.gradient(samples, s, terms, Q[k])
    return out


def chomp_gradient(
    workspace: WorkspaceCost,
    samples: CostSamples,
    rows: np.ndarray,
    Q: np.ndarray,
    dQ: np.ndarray,
    ddX: np.ndarray,
    weight: float,
) -> np.ndarray:
    """CHOMP's gradient of the workspace arc-length integral at the waypoints `rows`.

    For a body point with workspace velocity x' = J xi' and acceleration x'' (ddX, per
    waypoint and sphere), the integrand c(x)|x'| has gradient
    J^T |x'| [(I - x^ x^T) grad c - c kappa], kappa = (I - x^ x^T) x'' / |x'|^2: the
    part of the cost gradient along the motion and the curvature term make it independent
    of how fast the trajectory passes (Zucker et al.). Self-collision terms take the plain
    gradient weighted by |xi'|. Returns (len(rows), D), each multiplied by `weight` (dt).
    """
    M = len(workspace.robot.spheres)
    out = np.zeros((len(rows), Q.shape[1]))
    k, term = np.nonzero(samples.cost[rows] > 0.0)  # (waypoint, term) pairs in collision
    scene = term < M
    kk, tt = k[scene], term[scene]
    if kk.size:
        s = rows[kk]
        J = workspace.robot.sphere_jacobians_at(Q[kk], tt)  # (n, 3, D)
        v = np.matmul(J, dQ[kk, :, None])[:, :, 0]
        speed = np.maximum(np.linalg.norm(v, axis=1), 1e-9)[:, None]
        vh = v / speed

        def along(x):
            return x - np.sum(x * vh, axis=1, keepdims=True) * vh

        grad_c = samples.dcost[s, tt, None] * samples.direction[s, tt]
        kappa = along(ddX[kk, tt]) / speed**2
        gx = speed * (along(grad_c) - samples.cost[s, tt, None] * kappa)
        scatter_add(out, kk, np.einsum("nij,ni->nj", J, gx))
    kk, tt = k[~scene], term[~scene]
    if kk.size:
        g = workspace.gradients(samples, rows[kk], tt, Q[kk])
        scatter_add(out, kk, np.linalg.norm(dQ[kk], axis=1)[:, None] * g)
    return weight * out
