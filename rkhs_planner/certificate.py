"""Continuous collision certificate of a joint-space polyline (conservative advancement).

Between two states q_a and q_b of a polyline, linearly interpolated, a point of a body
moves at most sum_j |dq_j| r_j, where r_j bounds the point's distance from joint j's axis
along the segment: over every configuration (`motion_radii`), or tighter, the body's
ball's distance at q_a plus what the joints after j can add (`local_segment_motion`,
the grid's segments; bisected parts keep the global bound). A pair of bodies that is
d_a apart at q_a and d_b apart at q_b, whose relative motion is bounded by m, stays at least
(d_a + d_b - m) / 2 apart along the whole segment: the segment is certified for that pair
when d_a + d_b - m exceeds twice a tolerance for rounding. Any lower bounds on d serve:
the body spheres' bound first, then the convex hulls', then coal's exact mesh distance;
where even those do not certify, the segment is split at its midpoint and both halves are
certified in turn. This is the continuous path validation of HPP (progressive/dichotomy),
on pinocchio and coal.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numba import njit

from .settings import CERTIFICATE_MAX_DEPTH as MAX_DEPTH
from .settings import CERTIFICATE_MAX_SPLITS as MAX_SPLITS
from .settings import CERTIFICATE_MESH_GAIN as MESH_GAIN
from .settings import CERTIFICATE_TIGHTEN as TIGHTEN
from .settings import CERTIFICATE_TOLERANCE as TOLERANCE
from .trajectory import arc_times

if TYPE_CHECKING:
    from .validation import CollisionChecker


@dataclass(frozen=True)
class Certificate:
    """Outcome of certifying a polyline: `ok`, or the reason and where it failed.

    A certified polyline's `measure()` gives certified lower bounds on the smallest
    robot-scene and robot-robot distances over its whole continuous motion (m), made less
    pessimistic by exact distances where they are smallest (`_tightened`), and the lower
    bounds (S, P) at its own states with the mask of those that are exact mesh distances.
    It is a report, not part of the verdict, so it runs only when asked."""

    ok: bool
    reason: str = ""
    splits: int = 0  # states added by bisection
    exact_queries: int = 0  # hull and mesh distances computed
    collision_time: float | None = None
    collision_pair: int | None = None
    timed_out: bool = False  # the deadline came first: neither certified nor refuted
    measure: Callable[[], tuple[float, float, np.ndarray, np.ndarray]] | None = None
    vertex_bounds: np.ndarray | None = None  # (S, P) lower bounds at the polyline's states


def motion_radii(model: pin.Model, geometry_model: pin.GeometryModel, q: np.ndarray, dof: int):
    """r (dof, G): for each planned joint j and geometry g, an upper bound on the distance of
    any point of g from joint j's axis, over all configurations (0 where j does not move g;
    1 for a prismatic joint, whose unit motion moves every point by one).

    The joints after the first `dof` are held at the values in the full configuration `q`.
    A mesh's points are convex combinations of its vertices and a primitive lies in its
    bounding box, so the bound over those outline points (`point_radii`) holds for g."""
    data, outlines = _outlines_at(model, geometry_model, q)
    out = np.zeros((dof, len(outlines)))
    for g, (joint, points) in enumerate(outlines):
        out[:, g] = point_radii(model, data, joint, points, dof)
    return out


def _outlines_at(model: pin.Model, geometry_model: pin.GeometryModel, q: np.ndarray):
    """pinocchio data at the full configuration q (where the held joints are), and each
    geometry's parent joint with its outline points (`_outline`) in that joint's frame."""
    data = model.createData()
    pin.forwardKinematics(model, data, q)
    outlines = []
    for geometry in geometry_model.geometryObjects:
        placement = geometry.placement
        points = _outline(geometry.geometry) @ placement.rotation.T + placement.translation
        outlines.append((geometry.parentJoint, points))
    return data, outlines


def point_radii(
    model: pin.Model, data: pin.Data, joint: int, points: np.ndarray, dof: int
) -> np.ndarray:
    """r (dof,): for each planned joint j, an upper bound on the distance from j's axis of
    any point in the convex hull of `points` (k, 3), fixed in `joint`'s frame, over all
    configurations; `data` holds the forward kinematics at the held joints' values (those
    after the first `dof` are rigid on their parent there).

    For the points' own planned joint the bound is exact over the hull (the distance from
    an axis is convex). For an earlier joint i whose child on the way is c:
    r_i <= dist(o_c, axis_i) + max |p - o_c|, with max |p - o_c| bounded in turn by the
    constant offsets of the joints below and the points' reach about their own joint."""
    out = np.zeros(dof)
    own, points = in_planned_frame(model, data, joint, points, dof)
    if own == 0:
        return out
    reach = np.linalg.norm(points, axis=1).max()
    out[own - 1] = _axis_distance(model, own, points).max()
    child = own
    for i in _ancestors(model, own):
        offset = model.jointPlacements[child].translation
        out[i - 1] = _axis_distance(model, i, offset[None])[0] + reach
        reach += np.linalg.norm(offset)
        child = i
    return out


def in_planned_frame(
    model: pin.Model, data: pin.Data, joint: int, points: np.ndarray, dof: int
) -> tuple[int, np.ndarray]:
    """The planned joint that moves points fixed in `joint`'s frame (the first of `dof` on
    the way to the base, 0 for none: held joints are rigid at `data`'s configuration), and
    the points in that joint's frame."""
    own = joint
    while own > dof:
        own = model.parents[own]
    local = data.oMi[own].actInv(data.oMi[joint])
    return own, np.asarray(points, dtype=float) @ local.rotation.T + local.translation


def geometry_balls(model: pin.Model, geometry_model: pin.GeometryModel, q: np.ndarray, dof: int):
    """Per geometry: its planned joint (`in_planned_frame`), and the centre (in that joint's
    frame) and radius of a ball holding it (about its outline's box centre): what
    `local_segment_motion` bounds its distance from an axis by."""
    data, outlines = _outlines_at(model, geometry_model, q)
    n = len(outlines)
    own, centre, radius = np.zeros(n, np.int64), np.zeros((n, 3)), np.zeros(n)
    for g, (joint, points) in enumerate(outlines):
        own[g], points = in_planned_frame(model, data, joint, points, dof)
        centre[g] = 0.5 * (points.min(axis=0) + points.max(axis=0))
        radius[g] = np.linalg.norm(points - centre[g], axis=1).max()
    return own, centre, radius


def uncertified(a: np.ndarray, b: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Where a segment whose ends are at least a and b from an obstacle, and whose points
    move at most m, is not certified by those bounds: a + b - m within twice the rounding
    tolerance."""
    return a + b - m <= 2.0 * TOLERANCE


def meshes_may_certify(a: np.ndarray, b: np.ndarray, m: np.ndarray) -> np.ndarray:
    """Where the meshes' distances could still certify such a segment: MESH_GAIN more than
    the bounds a and b at both ends would."""
    return ~uncertified(a + MESH_GAIN, b + MESH_GAIN, m)


def segment_ends(segments: np.ndarray) -> np.ndarray:
    """(S, ...) the states at either end of the marked segments (S - 1, ...)."""
    out = np.zeros((segments.shape[0] + 1, *segments.shape[1:]), bool)
    out[:-1] |= segments
    out[1:] |= segments
    return out


def short_pairs(bound: np.ndarray, move: np.ndarray) -> np.ndarray:
    """The pairs (columns of bounds (S, P) at a polyline's states and motions (S-1, P) of
    its segments) that some segment may leave uncertified: those whose smallest bound,
    twice, less their largest motion is within the rounding tolerance. Every segment is
    certified for the other pairs."""
    low = bound.min(axis=0)
    return np.flatnonzero(uncertified(low, low, move.max(axis=0, initial=0.0)))


@njit(cache=True)
def local_segment_motion(Q, C, R, p, kind, axis, radius, radii, pair_a, pair_b, n_robot):
    """(S-1, P) bounds on each pair's relative motion over each segment of the polyline Q
    (S, dof), tighter than `segment_motion`'s: a point of geometry g is, along the segment,
    at most d + sum_{k > j} |dq_k| r_k from joint j's axis, d its ball's distance (centre
    distance plus radius) at the segment's start and r the global radii (`motion_radii`,
    (dof, G)): only the joints after j move g relative to j's axis. The smaller of that
    and r_j is g's radius about j on this segment, and the pair weights are formed from
    those radii as `pair_weights` forms them from the global ones. C (S, G, 3): the balls'
    centres at Q (`geometry_balls`); R, p: the joint placements at Q (`chain.placements`);
    kind, axis: the chain's (planned joint j is chain joint j + 1)."""
    S, dof = Q.shape
    G, P = radius.size, pair_a.size
    out = np.zeros((S - 1, P))
    r = np.zeros((dof, G))
    m = np.zeros(G)
    dq = np.zeros(dof)
    u = np.zeros((dof, 3))  # each planned joint's axis in the world at the segment's start
    for s in range(S - 1):
        for j in range(dof):
            dq[j] = abs(Q[s + 1, j] - Q[s, j])
            for k in range(3):
                u[j, k] = (
                    R[s, j + 1, k, 0] * axis[j + 1, 0]
                    + R[s, j + 1, k, 1] * axis[j + 1, 1]
                    + R[s, j + 1, k, 2] * axis[j + 1, 2]
                )
        for g in range(G):
            growth = 0.0  # sum over the joints after j of |dq_k| r_k, built from the last
            m[g] = 0.0
            for j in range(dof - 1, -1, -1):
                r[j, g] = radii[j, g]
                if radii[j, g] > 0.0 and kind[j + 1] == 0:  # revolute: the local distance
                    vx = C[s, g, 0] - p[s, j + 1, 0]
                    vy = C[s, g, 1] - p[s, j + 1, 1]
                    vz = C[s, g, 2] - p[s, j + 1, 2]
                    along = vx * u[j, 0] + vy * u[j, 1] + vz * u[j, 2]
                    d = math.sqrt(max(vx * vx + vy * vy + vz * vz - along * along, 0.0))
                    r[j, g] = min(radii[j, g], d + radius[g] + growth)
                growth += dq[j] * radii[j, g]
                m[g] += dq[j] * r[j, g]
        for q in range(P):
            a, b = pair_a[q], pair_b[q]
            if b >= n_robot:
                out[s, q] = m[a]
                continue
            total = 0.0
            for j in range(dof):
                moves_a, moves_b = radii[j, a] > 0.0, radii[j, b] > 0.0
                if moves_a and not moves_b:
                    total += dq[j] * r[j, a]
                elif moves_b and not moves_a:
                    total += dq[j] * r[j, b]
            out[s, q] = total
    return out


def segment_motion(Q: np.ndarray, W: np.ndarray) -> np.ndarray:
    """(S-1, P) bounds on each pair's relative motion over each segment of the polyline Q
    (m), from the pair weights W (`pair_weights`)."""
    return np.abs(np.diff(Q, axis=0)) @ W.T


def inherited_bounds(
    reference: np.ndarray,
    reference_bounds: np.ndarray,
    Q: np.ndarray,
    W: np.ndarray,
    move: np.ndarray,
) -> np.ndarray:
    """Lower bounds (S, P) on pair distances at states Q (S, D), from a polyline `reference`
    (R, D) with lower bounds (R, P) at its vertices: a distance falls at most by the pair's
    motion bound (`pair_weights` W), so each state q, matched to the point x of the
    reference at the same share of arc length, has B(q) >= B(x) - |q - x| @ W, and B(x) is
    the better of x's segment ends less their motion to x. A path that stays near the
    reference (a timed one, within a millimetre) inherits its exact distances instead of
    the spheres'.

    A pair whose smallest bound on the reference, less the largest such motions, still
    certifies every segment of Q (motions `move`, `segment_motion`) gets that one number at
    every state: most pairs are far, and only the near ones are bounded state by state."""
    share, mine = arc_times(reference), arc_times(Q)
    k = np.clip(np.searchsorted(share, mine, side="right") - 1, 0, len(reference) - 2)
    span = np.maximum(share[k + 1] - share[k], 1e-300)
    u = np.clip((mine - share[k]) / span, 0.0, 1.0)[:, None]
    a, b = reference[k], reference[k + 1]
    x = a + u * (b - a)
    away = np.abs(Q - x).max(axis=0) + np.abs(np.diff(reference, axis=0)).max(axis=0)
    floor = reference_bounds.min(axis=0) - away @ W.T
    near = np.flatnonzero((floor <= 0.0) | uncertified(floor, floor, move.max(axis=0)))
    out = np.empty((len(Q), len(floor)))
    out[:] = floor
    if near.size:
        Wn, Bn = W[near].T, reference_bounds[:, near]
        at_x = np.maximum(Bn[k] - np.abs(x - a) @ Wn, Bn[k + 1] - np.abs(x - b) @ Wn)
        out[:, near] = at_x - np.abs(Q - x) @ Wn
    return out


def pair_weights(radii: np.ndarray, pair_a: np.ndarray, pair_b: np.ndarray, n_robot: int):
    """W (P, dof): a pair's relative motion along a segment is at most |dq| @ W[p].

    A robot-scene pair moves with the robot geometry's radii. For two robot geometries,
    seen from the one nearer the base, the other moves only by the joints between them:
    the joints that move one of them and not the other, each with that one's radius."""
    W = np.zeros((len(pair_a), radii.shape[0]))
    scene = pair_b >= n_robot
    W[scene] = radii[:, pair_a[scene]].T
    a, b = radii[:, pair_a[~scene]].T, radii[:, pair_b[~scene]].T
    moves_a, moves_b = a > 0, b > 0
    W[~scene] = np.where(moves_a & ~moves_b, a, 0.0) + np.where(moves_b & ~moves_a, b, 0.0)
    return W


def _ancestors(model: pin.Model, joint: int):
    j = model.parents[joint]
    while j > 0:
        yield j
        j = model.parents[j]


def _axis_distance(model: pin.Model, joint: int, points: np.ndarray) -> np.ndarray:
    """Distances of points (k, 3), in joint's frame, from its axis (inf-safe: a prismatic
    joint's motion is counted as 1 per unit, returned as 1)."""
    name = model.joints[joint].shortname()
    if "Revolute" not in name and name[-2] != "R":
        return np.ones(len(points))
    if name.endswith("Unaligned"):
        axis = np.asarray(model.joints[joint].extract().axis, dtype=float)
    else:
        axis = np.eye(3)["XYZ".index(name[-1])]
    along = points @ axis
    return np.sqrt(np.maximum((points**2).sum(axis=1) - along**2, 0.0))


def _outline(shape) -> np.ndarray:
    """Points (k, 3) whose convex hull holds the shape, in its own frame."""
    if hasattr(shape, "vertices"):
        return np.asarray(shape.vertices(), dtype=float)
    shape.computeLocalAABB()
    lo, hi = np.asarray(shape.aabb_local.min_), np.asarray(shape.aabb_local.max_)
    corners = np.array(np.meshgrid([0, 1], [0, 1], [0, 1], indexing="ij")).reshape(3, -1).T
    return lo + corners * (hi - lo)


class _Bounds:
    """Lower bounds on pair distances at states of the polyline, tightened on demand: the
    spheres' bound, then the convex hulls' (a few microseconds), then the meshes' exact
    distance (about a hundred). The polyline's own states come first, then the states
    bisection adds; the rows are one array, grown as states are added."""

    def __init__(
        self,
        checker: CollisionChecker,
        Q: np.ndarray,
        bound: np.ndarray,
        deadline: float | None = None,
        hulled: np.ndarray | None = None,
    ):
        self.checker = checker
        self.deadline = deadline  # time.perf_counter() value; past it, nothing is tightened
        self.timed_out = False
        self.size = self.grid_size = len(Q)
        self.Q = np.array(Q, dtype=float)
        self.value = np.array(bound, dtype=float)
        self.level = np.zeros(bound.shape, np.int8)  # 0 spheres, 1 hull, 2 mesh
        if hulled is not None:  # the bounds that are the hulls' distance already
            self.level[hulled] = 1
        self.queries = 0

    @property
    def grid_value(self) -> np.ndarray:
        """The bounds at the polyline's own states (a view: tightening writes into it)."""
        return self.value[: self.grid_size]

    @property
    def grid_level(self) -> np.ndarray:
        """What each grid bound is: 0 spheres, 1 hulls, 2 meshes (a view)."""
        return self.level[: self.grid_size]

    def tighten_grid(self, move: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tighten, a level at a time, both ends of every pair on a polyline segment that
        its bounds do not certify (hulls, then meshes where still short); returns the
        (segment, pair) entries still short, which need bisection, in segment then pair
        order. The same tightening as `certify`'s loop does per segment, batched over the
        whole grid: each state is placed once per level. Only the pairs whose smallest
        bound is within half the largest motion can be short, and only those columns are
        looked at. The meshes are queried only for a segment that MESH_GAIN more at both
        ends would certify; the others go to bisection with their hulls' bounds."""
        value, level = self.grid_value, self.grid_level
        cols = short_pairs(value, move)
        if not cols.size:
            return np.empty(0, np.int64), np.empty(0, np.int64)
        v, m = value[:, cols], move[:, cols]
        short = uncertified(v[:-1], v[1:], m)
        for _ in range(2):
            hopeful = segment_ends(short & meshes_may_certify(v[:-1], v[1:], m))
            at = level[:, cols]
            need = segment_ends(short) & ((at == 0) | ((at == 1) & hopeful))
            state, column = np.nonzero(need)
            self.tighten(state, cols[column])
            v = value[:, cols]
            short = uncertified(v[:-1], v[1:], m)
        segment, column = np.nonzero(short)
        return segment, cols[column]

    def add(self, states: np.ndarray, near: float) -> np.ndarray:
        """Append states (their sphere bounds measured in one call); their indices."""
        bounds = self.checker.lower_bounds(states, near=near)
        first, self.size = self.size, self.size + len(states)
        if self.size > len(self.Q):
            grow = max(self.size, 2 * len(self.Q)) - len(self.Q)
            self.Q, self.value, self.level = (
                np.concatenate([x, np.empty((grow, x.shape[1]), x.dtype)])
                for x in (self.Q, self.value, self.level)
            )
        self.Q[first : self.size] = states
        self.value[first : self.size] = bounds
        self.level[first : self.size] = 0
        return np.arange(first, self.size)

    def motions(self, a: np.ndarray, b: np.ndarray, pair: np.ndarray, W: np.ndarray):
        """The relative motion bound of each entry's pair over its segment (a, b) (state
        indices, one per entry), from the pair weights W."""
        return np.einsum("ij,ij->i", np.abs(self.Q[b] - self.Q[a]), W[pair])

    def tighten_entries(self, a, b, pair, m, rounds: int) -> None:
        """`rounds` times (hulls, then meshes): both ends of each (segment a-b, pair) entry
        whose bounds do not certify its motion m are tightened a level, to the meshes only
        where MESH_GAIN more at both ends would certify it."""
        P = self.value.shape[1]
        for _ in range(rounds):
            va, vb = self.value[a, pair], self.value[b, pair]
            short = uncertified(va, vb, m)
            if not short.any():
                return
            hopeful = short & meshes_may_certify(va, vb, m)
            ends = np.concatenate([a, b])
            pairs = np.concatenate([pair, pair])
            open_ = np.concatenate([short, short]) & (
                (self.level[ends, pairs] == 0) | np.concatenate([hopeful, hopeful])
            )
            state, pairs = np.divmod(np.unique(ends[open_] * P + pairs[open_]), P)
            self.tighten(state, pairs)

    def tighten(self, state: np.ndarray, pair: np.ndarray) -> None:
        """One level tighter for each (state, pair) entry, in state order, each entry once:
        the hulls' bound for those at the spheres' (all in one compiled call,
        `CollisionChecker.hull_bounds`), the meshes' exact distance for those at the hulls'
        (state by state); nothing once the deadline has passed (`timed_out`)."""
        level = self.level[state, pair]
        open_ = level < 2
        state, pair, level = state[open_], pair[open_], level[open_]
        if not state.size or self.late():
            return
        hull = level == 0
        if hull.any():
            s, p = state[hull], pair[hull]
            bounds = self.checker.hull_bounds(self.Q, s, p)
            self.value[s, p] = np.maximum(self.value[s, p], bounds)
            self.level[s, p] = 1
            self.queries += s.size
        placed = -1
        for s, p in zip(state[~hull].tolist(), pair[~hull].tolist(), strict=True):
            if s != placed:
                if self.late():
                    return
                self.checker.place(self.Q[s])
                placed = s
            self._measure(s, p)

    def late(self) -> bool:
        """Whether the deadline has passed (once past, it stays past)."""
        if not self.timed_out and self.deadline is not None:
            self.timed_out = time.perf_counter() > self.deadline
        return self.timed_out

    def exact(self, state: int, pair: int) -> None:
        """The mesh distance of one pair at `state`, skipping the hull's bound."""
        if self.level[state, pair] < 2:
            self.checker.place(self.Q[state])
            self._measure(state, pair)

    def _measure(self, state: int, pair: int) -> None:
        """The exact mesh distance where the last `place` put the robot (the max only
        guards against rounding below a bound already held)."""
        self.value[state, pair] = max(self.value[state, pair], self.checker.mesh_distance(pair))
        self.level[state, pair] = 2
        self.queries += 1

    def first_collision(self, state: np.ndarray, pair: np.ndarray) -> int | None:
        """The first (state, pair) entry, in the order given, that collides, or None: the
        hulls' bounds of every entry the spheres leave unclear in one call (their
        distance is a bound it keeps), then the dense check's mesh test where those do not
        clear (each entry once; None once the deadline has passed, and `certify` says it
        timed out)."""
        unclear = np.flatnonzero(self.value[state, pair] <= 0.0)
        if not unclear.size:
            return None
        self.tighten(state[unclear], pair[unclear])
        for k in unclear.tolist():
            s, p = int(state[k]), int(pair[k])
            if self.late():
                return None  # undecided, and `certify` says so
            if self.value[s, p] > 0.0:
                continue
            self.checker.place(self.Q[s])
            if self.checker.pair_hits(p):
                return k
        return None


def certify(
    checker: CollisionChecker,
    t: np.ndarray,
    Q: np.ndarray,
    bound: np.ndarray,
    move: np.ndarray,
    deadline: float | None = None,
    max_splits: int = MAX_SPLITS,
    hulled: np.ndarray | None = None,
    report_move: Callable[[], np.ndarray] | None = None,
) -> Certificate:
    """Certify the polyline through states Q (S, D) at times t, whose states are already
    known to be collision-free, given sphere lower bounds `bound` (S, P) at them, measured
    on the spheres wherever below the largest segment motion in `move` (`segment_motion`).
    The bisection runs breadth first, one level of midpoints at a time (their sphere
    bounds in one call), each level's (segment, pair) entries as arrays. A `deadline`
    (time.perf_counter() value) passed during it ends it undecided; more than `max_splits`
    bisections fail it (a work bound, deterministic unlike the deadline). `hulled` (S, P)
    marks the bounds that are the convex hulls' distance already (the dense check measured
    them), which are not measured again. `report_move`, if given, makes the tighter motion
    bounds that the clearance report uses where `move` (then the global bound,
    `segment_motion`) certified every segment alone."""
    W = checker.motion_weights
    store = _Bounds(checker, Q, bound, deadline, hulled)
    scene = np.arange(W.shape[0]) < checker.scene_pairs.stop
    leaves = {True: np.inf, False: np.inf}  # smallest clearance of bisected parts
    t = np.asarray(t, dtype=float)

    def failure(reason: str, at: float, pair: int) -> Certificate:
        return Certificate(
            False,
            reason,
            splits=splits,
            exact_queries=store.queries,
            collision_time=at,
            collision_pair=pair,
        )

    def undecided() -> Certificate:
        return Certificate(
            False, "time limit reached during the certificate", splits=splits,
            exact_queries=store.queries, timed_out=True,
        )  # fmt: skip

    splits, depth = 0, 0
    # a level: its segments (state indices a, b, times ta, tb) and its entries, each a
    # segment (index into the level, ascending) and a pair not yet certified on it
    grid_segment, pair = store.tighten_grid(move)
    rows, entry = np.unique(grid_segment, return_inverse=True)
    a, b, ta, tb = rows, rows + 1, t[rows], t[rows + 1]
    while entry.size:  # breadth first: one level of bisection at a time, in time order
        if store.late():
            return undecided()
        ea, eb = a[entry], b[entry]
        m = store.motions(ea, eb, pair, W)
        store.tighten_entries(ea, eb, pair, m, 0 if depth == 0 else 2)
        if store.timed_out:  # a bound it needed was not tightened
            return undecided()
        c = 0.5 * (store.value[ea, pair] + store.value[eb, pair] - m)
        if depth:
            clear = c > TOLERANCE
            for kind in (True, False):
                mine = clear & (scene[pair] == kind)
                if mine.any():
                    leaves[kind] = min(leaves[kind], float(c[mine].min()))
        short = c <= TOLERANCE
        if not short.any():
            break
        split, entry = np.unique(entry[short], return_inverse=True)  # ascending, as in time
        pair, near = pair[short], float(m[short].max())
        first = split[0]
        if depth >= MAX_DEPTH or splits + split.size > max_splits:
            return failure(
                f"motion between t={ta[first]:.4f} and t={tb[first]:.4f} could not be "
                f"certified ({checker.pair_name(int(pair[0]))}, {depth} bisections)",
                float(ta[first]),
                int(pair[0]),
            )
        a, b, ta, tb = a[split], b[split], ta[split], tb[split]
        mid, tm = store.add(0.5 * (store.Q[a] + store.Q[b]), near=near), 0.5 * (ta + tb)
        splits += split.size
        if (hit := store.first_collision(mid[entry], pair)) is not None:
            s, p = int(entry[hit]), int(pair[hit])
            return failure(
                f"collision at t={tm[s]:.4f} ({checker.pair_name(p)}) between two checked states",
                float(tm[s]),
                p,
            )
        # each split segment's halves, (a, mid) then (mid, b), with its pairs
        a, b = np.stack([a, mid], axis=1).ravel(), np.stack([mid, b], axis=1).ravel()
        ta, tb = np.stack([ta, tm], axis=1).ravel(), np.stack([tm, tb], axis=1).ravel()
        halves = np.concatenate([2 * entry, 2 * entry + 1])
        order = np.argsort(halves, kind="stable")
        entry, pair = halves[order], np.concatenate([pair, pair])[order]
        depth += 1
    if store.timed_out:
        return undecided()

    def measure() -> tuple[float, float, np.ndarray, np.ndarray]:
        c = _tightened(store, move if report_move is None else report_move())
        out = []
        for kind in (True, False):
            cols = scene if kind else ~scene
            direct = c[:, cols][c[:, cols] > TOLERANCE]  # the others were bisected
            out.append(min(float(direct.min(initial=np.inf)), leaves[kind]))
        return out[0], out[1], store.grid_value, store.grid_level == 2

    return Certificate(
        True,
        "",
        splits=splits,
        exact_queries=store.queries,
        measure=measure,
        vertex_bounds=store.grid_value,
    )


def _tightened(store: _Bounds, move: np.ndarray) -> np.ndarray:
    """(S-1, P) clearance bounds (d_a + d_b - m) / 2 of the polyline's own segments, with the
    smallest made less pessimistic: of the TIGHTEN candidates of lowest bound, the lowest
    gets exact end distances until the lowest has exact ends (or passes the candidates'
    ceiling, which bounds all the others)."""
    value, level = store.grid_value, store.grid_level
    c = 0.5 * (value[:-1] + value[1:] - move)
    flat = np.where(c > TOLERANCE, c, np.inf).ravel()
    if not flat.size:
        return c
    k = min(TIGHTEN, flat.size) - 1
    candidates = np.argpartition(flat, k)[: k + 1]
    ceiling = flat[candidates].max()
    rows, cols = np.divmod(candidates, move.shape[1])
    for _ in range(TIGHTEN):
        now = 0.5 * (value[rows, cols] + value[rows + 1, cols] - move[rows, cols])
        now = np.where(now > TOLERANCE, now, np.inf)
        j = int(np.argmin(now))
        i, p = int(rows[j]), int(cols[j])
        if not now[j] < ceiling or (level[i, p] == 2 and level[i + 1, p] == 2):
            break
        for s in (i, i + 1):
            store.exact(s, p)
    return 0.5 * (value[:-1] + value[1:] - move)
