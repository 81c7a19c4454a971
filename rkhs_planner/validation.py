"""The dense exact check: robot collision meshes against the scene and against themselves.

A trajectory passes only if every state of a dense grid (joint step at most `max_step` rad
between neighbours) is collision-free, within limits, and the ends meet start and goal.
Every grid state is checked. The body spheres cover the collision meshes, so a sphere
distance (less the stated padding) is a lower bound on the mesh distance of each pair;
pairs whose bound is positive are clear, and the rest are measured exactly by coal on the
meshes. The smallest clearance is exact when below `exact_below`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from . import sdf
from .certificate import MAX_SPLITS, certify, pair_weights, segment_motion
from .robot import Robot
from .scene import Scene

MAX_STEP = 0.01
MAX_STATES = 20000
EXACT_BELOW = 0.02
LIMIT_TOL = 1e-9
ENDPOINT_TOL = 1e-6
WITNESS_DECIMALS = 5  # witness distances, points and normals, rounded (m)


@dataclass(frozen=True)
class ValidationReport:
    """Outcome of the dense check; `reason` says why when `ok` is false."""

    ok: bool
    reason: str
    min_clearance: float  # smallest robot-scene distance (m): exact below EXACT_BELOW
    min_self_clearance: float
    states: int  # grid states checked
    exact_queries: int  # pair distances computed by coal on the meshes
    collision_time: float | None = None
    collision_pair: int | None = None  # index into CollisionChecker's pairs
    collisions: tuple[tuple[float, int], ...] = ()  # (time, pair) opening each colliding run
    certified_clearance: float = np.nan  # lower bound over the continuous motion (m)
    certified_self_clearance: float = np.nan
    splits: int = 0  # states the certificate added between grid states
    timed_out: bool = False  # the deadline ended the check undecided
    path_times: np.ndarray | None = None  # the certified polyline: its vertices' times...
    path_states: np.ndarray | None = None  # ...and configurations (linear in between)


def _failure(reason: str, states: int = 0, at: float | None = None) -> ValidationReport:
    return ValidationReport(False, reason, np.nan, np.nan, states, 0, at)


class CollisionChecker:
    """Exact collision and distance queries for one robot in one scene, with scratch data."""

    def __init__(self, robot: Robot, scene: Scene, exact_below: float = EXACT_BELOW):
        self.robot = robot
        self.scene = scene
        self.exact_below = exact_below
        gm = robot.collision_model  # the robot's own; scene objects are queried through coal
        self.n_robot = gm.ngeoms
        # geometry g < n_robot is the robot's, g >= n_robot the scene's object g - n_robot;
        # pairs are index arrays, not pinocchio collision pairs (registered one at a time,
        # those made set-up quadratic in the number of objects)
        self._shapes = [g.geometry for g in gm.geometryObjects] + [
            o.geometry for o in scene.objects
        ]
        self._names = [g.name for g in gm.geometryObjects] + [
            f"scene/{o.name}" for o in scene.objects
        ]
        self._scene_transforms = [o.transform for o in scene.objects]
        n_robot, n_obj = self.n_robot, len(scene)
        scene_a = np.repeat(np.arange(n_robot), n_obj)
        scene_b = n_robot + np.tile(np.arange(n_obj), n_robot)
        own = np.array(robot.self_pairs, dtype=int).reshape(-1, 2)
        self.geometry_model = gm
        pairs = np.concatenate([np.stack([scene_a, scene_b], axis=1), own])
        self.pair_a, self.pair_b = pairs[:, 0].copy(), pairs[:, 1].copy()
        self.is_self = self.pair_b < self.n_robot
        self.motion_weights = pair_weights(
            robot.motion_radii, self.pair_a, self.pair_b, self.n_robot
        )
        n_scene = self.n_robot * len(scene)  # scene pairs come first, then the robot's own
        self.scene_pairs, self.own_pairs = slice(0, n_scene), slice(n_scene, len(pairs))
        self.data = robot.model.createData()
        self.geometry_data = pin.GeometryData(gm)
        self._hull_request = coal.DistanceRequest()
        self._hull_request.enable_signed_distance = True
        self._hull_result = coal.DistanceResult()
        self._distance_request = coal.DistanceRequest()
        self._distance_result = coal.DistanceResult()
        self._collision_request = coal.CollisionRequest()
        self._collision_result = coal.CollisionResult()
        self._prepare_bounds()

    def _prepare_bounds(self) -> None:
        """Where each pair's sphere lower bound comes from: a scene pair's (link, object)
        cell of `sdf.link_bounds`, a self pair's group of sphere pairs."""
        robot = self.robot
        g = robot.geometry_links
        groups = robot.self_link_pairs
        links = robot.geometry_links[self.pair_a[self.scene_pairs]]
        self._scene_pair_cell = (
            links * len(self.scene) + self.pair_b[self.scene_pairs] - self.n_robot
        )
        self._self_pair_group = np.array(
            [
                groups.index((int(g[a]), int(g[b])))
                for a, b in zip(self.pair_a[self.is_self], self.pair_b[self.is_self], strict=True)
            ],
            dtype=int,
        )

    def lower_bounds(self, Q: np.ndarray, near: float = EXACT_BELOW) -> np.ndarray:
        """Lower bounds (S, P) on every pair's mesh distance at S states, from the spheres.

        Each link's ball (holding all its spheres) gives a first bound; only where that is
        below `near` are the link's spheres themselves measured."""
        robot = self.robot
        spheres = robot.spheres
        placements = robot.joint_placements(Q)
        C = robot.points(placements, spheres.joint, spheres.center)  # (S, M, 3)
        joint, centre, radius = robot.link_balls
        L = robot.points(placements, joint, centre)  # (S, links, 3)
        S = len(C)
        per_link = np.empty((S, 0))
        if self.scene_pairs.stop:
            start, size = robot.sphere_runs
            sc = self.scene
            per_link = sdf.link_bounds(
                C, spheres.radius, L, radius, start, size, *sc._boxes, sc._codes, float(near)
            ).reshape(S, -1)  # (S, links x objects)
        per_group = np.empty((S, 0))
        if self.own_pairs.stop > self.own_pairs.start:
            per_group = robot.self_distances(C, L, near)[0]
        return sdf.pair_bounds(
            per_link, self._scene_pair_cell, per_group, self._self_pair_group, spheres.padding
        )

    def place(self, q: np.ndarray) -> None:
        """Put every robot geometry where arm configuration q holds it."""
        pin.updateGeometryPlacements(
            self.robot.model,
            self.data,
            self.geometry_model,
            self.geometry_data,
            self.robot.full_configuration(q),
        )

    def pair_distances(self, q: np.ndarray, pairs: np.ndarray) -> np.ndarray:
        """Exact mesh distances of the given collision pairs at arm configuration q."""
        self.place(q)
        return np.array([self._mesh_distance(p) for p in pairs])

    def _transform(self, g: int) -> coal.Transform3s:
        """Where geometry g is: a robot geometry where the last `place` put it."""
        if g >= self.n_robot:
            return self._scene_transforms[g - self.n_robot]
        M = self.geometry_data.oMg[g]
        return coal.Transform3s(M.rotation, M.translation)

    def _placed(self, pair: int, hulls: bool = False) -> tuple:
        """(shape, transform) of both sides of a pair where the last `place` put the robot;
        robot meshes as their convex hulls when `hulls`."""
        a, b = int(self.pair_a[pair]), int(self.pair_b[pair])
        shape_a = self._hull(a) if hulls else self._shapes[a]
        shape_b = self._hull(b) if hulls and b < self.n_robot else self._shapes[b]
        return shape_a, self._transform(a), shape_b, self._transform(b)

    def _mesh_distance(self, pair: int) -> float:
        """Exact mesh distance of one pair where the last `place` put the robot."""
        result = self._distance_result
        result.clear()
        return float(coal.distance(*self._placed(pair), self._distance_request, result))

    def _hull(self, g: int):
        """A convex stand-in for robot geometry g (`Robot.hulls`; a primitive as is): unlike
        a mesh it has a signed distance with a meaningful direction in contact, and it
        bounds the mesh's distance from below."""
        hull = self.robot.hulls[int(g)]
        return self._shapes[int(g)] if hull is None else hull

    def witness(self, q: np.ndarray, pair: int) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance of a pair through convex hulls at q, its witness points on both
        sides (world) and the unit normal from the first geometry towards the second: moving
        the first point along -normal (or the second along +normal) separates them."""
        self.place(q)
        d, result = self._hull_query(pair)
        n = np.asarray(result.normal, dtype=float)
        n = n / max(np.linalg.norm(n), 1e-12)
        p1, p2 = result.getNearestPoint1(), result.getNearestPoint2()
        # coal's GJK/EPA answers vary by ~1e-11 with the queries made before in the process;
        # rounded to 10 micrometres, a plan does not depend on what was planned before it
        return tuple(np.round(x, WITNESS_DECIMALS) for x in (float(d), p1, p2, n))

    def _hull_distance(self, pair: int) -> float:
        """Signed distance of a pair's convex hulls where the last `place` put the robot:
        a lower bound on the meshes' distance."""
        return float(self._hull_query(pair)[0])

    def _hull_query(self, pair: int):
        """coal's signed distance between the pair's convex stand-ins, and its result."""
        result = self._hull_result
        result.clear()
        return coal.distance(*self._placed(pair, hulls=True), self._hull_request, result), result

    def pair_collides(self, pair: int) -> bool:
        """Exact collision test of one pair where the last `place` put the robot."""
        result = self._collision_result
        result.clear()
        coal.collide(*self._placed(pair), self._collision_request, result)
        return result.isCollision()

    def state_is_free(self, q: np.ndarray) -> tuple[bool, str]:
        """Exact check of one state against the scene and itself, with the offending pair."""
        near = np.flatnonzero(self.lower_bounds(np.asarray(q)[None], near=0.0)[0] <= 0.0)
        self.place(q)
        for p in near:
            if self.pair_collides(p):
                return False, self.pair_name(p)
        return True, ""

    def pair_name(self, p: int) -> str:
        return f"{self._names[self.pair_a[p]]} - {self._names[self.pair_b[p]]}"

    def dense_grid(self, trajectory, max_step: float = MAX_STEP) -> tuple[np.ndarray, np.ndarray]:
        """Times and states with joint steps of at most max_step, or raise if over MAX_STATES."""
        n = 256
        while True:
            t = np.linspace(0.0, 1.0, n)
            Q = trajectory(t)
            step = np.abs(np.diff(Q, axis=0)).max()
            if not np.isfinite(step) or step <= max_step:
                return t, Q
            n = int(np.ceil(n * step / max_step * 1.1)) + 1
            if n > MAX_STATES:
                raise OverflowError(
                    f"trajectory needs more than {MAX_STATES} states at {max_step} rad steps"
                )

    def check(
        self,
        trajectory,
        max_step: float = MAX_STEP,
        collect: int = 1,
        deadline: float | None = None,
        ends: tuple[np.ndarray, np.ndarray] | None = None,
        max_splits: int = MAX_SPLITS,
    ) -> ValidationReport:
        """Validate a trajectory (callable t -> (len(t), 7)) on [0, 1]: `check_path` of its
        dense grid, the polyline whose vertices are at most `max_step` rad apart (the path
        a user executes, written to the trajectory file). It must meet `ends`, the
        problem's start and goal (default: the trajectory's own `start` and `goal`)."""
        try:
            t, Q = self.dense_grid(trajectory, max_step)
        except OverflowError as exc:
            return _failure(str(exc))
        start, goal = ends if ends is not None else (trajectory.start, trajectory.goal)
        return self.check_path(t, Q, start, goal, collect, deadline, max_splits)

    def check_path(
        self,
        t: np.ndarray,
        Q: np.ndarray,
        start: np.ndarray,
        goal: np.ndarray,
        collect: int = 1,
        deadline: float | None = None,
        max_splits: int = MAX_SPLITS,
    ) -> ValidationReport:
        """Validate the polyline through states Q (S, 7) at times t, linear in between: it
        meets start and goal, its vertices are within the limits (so is every state between
        them), and its continuous motion is certified collision-free (`certificate`).

        Pairs whose sphere bound is positive at a vertex are clear there; the others are
        measured on the meshes. On collision, the first state and pair of up to `collect`
        separate colliding runs of vertices are reported (the optimizer turns each into a
        correction term); a collision between vertices is found by the certificate's
        bisection. On success the smallest clearances at the vertices are made exact where
        below the checker's `exact_below`: pairs are measured from the lowest bound up until
        the bound passes the smallest distance found (branch and bound; the bounds are
        lower bounds), and the report holds the certified lower bound over the motion.
        Past `deadline` (a time.perf_counter() value) the certificate stops undecided
        (`timed_out`) and the vertex clearances are not made exact; `max_splits` bounds its
        bisections (`certificate.certify`)."""
        t, Q = np.asarray(t, dtype=float), np.asarray(Q, dtype=float)
        robot = self.robot
        if not np.all(np.isfinite(Q)):
            return _failure("trajectory has NaN states", len(Q))
        ends = max(np.abs(Q[0] - start).max(), np.abs(Q[-1] - goal).max())
        if ends > ENDPOINT_TOL:
            return _failure(f"trajectory misses start or goal by {ends:.2e} rad", len(Q))
        excess = np.maximum(Q - robot.upper, robot.lower - Q)
        if excess.max() > LIMIT_TOL:
            k, j = np.unravel_index(np.argmax(excess), excess.shape)
            return _failure(
                f"{robot.joint_names[j]} exceeds its limit by {excess[k, j]:.2e} rad "
                f"at t={t[k]:.3f}",
                len(Q),
                float(t[k]),
            )
        move = segment_motion(Q, self.motion_weights)
        bound = self.lower_bounds(Q, near=max(self.exact_below, float(move.max(initial=0.0))))
        queries = 0
        hits: list[tuple[int, int]] = []  # (state, pair) opening each run of colliding states
        last_hit = -2
        for k in np.flatnonzero((bound <= 0.0).any(axis=1)):
            pairs = np.flatnonzero(bound[k] <= 0.0)
            self.place(Q[k])
            queries += pairs.size
            hit = next((p for p in pairs if self._pair_hits(p)), None)
            if hit is not None:
                if k > last_hit + 1:
                    hits.append((int(k), int(hit)))
                last_hit = k
                if len(hits) >= collect:
                    break
        scene, own = self.scene_pairs, self.own_pairs
        if hits:
            k, p = hits[0]
            what = "self-collision" if self.is_self[p] else "collision"
            return ValidationReport(
                False,
                f"{what} at t={t[k]:.3f} ({self.pair_name(p)}) under the dense mesh check",
                float(bound[:k, scene].min(initial=np.inf)),
                float(bound[:k, own].min(initial=np.inf)),
                k,
                queries,
                float(t[k]),
                p,
                tuple((float(t[i]), j) for i, j in hits),
            )
        cert = certify(self, t, Q, bound, move, deadline, max_splits)
        queries += cert.exact_queries
        if cert.timed_out:
            return ValidationReport(
                False, cert.reason, np.nan, np.nan, len(Q), queries, timed_out=True
            )
        if not cert.ok:
            p = cert.collision_pair
            return ValidationReport(
                False,
                f"{cert.reason} under the continuous certificate",
                float(bound[:, scene].min(initial=np.inf)),
                float(bound[:, own].min(initial=np.inf)),
                len(Q),
                queries,
                cert.collision_time,
                p,
                ((cert.collision_time, p),),
                splits=cert.splits,
            )
        late = deadline is not None and time.perf_counter() > deadline
        clear, n1 = self._smallest(Q, cert.bounds, scene, late, cert.exact)
        clear_self, n2 = self._smallest(Q, cert.bounds, own, late, cert.exact)
        return ValidationReport(
            True,
            "",
            clear,
            clear_self,
            len(Q),
            queries + n1 + n2,
            certified_clearance=cert.clearance,
            certified_self_clearance=cert.self_clearance,
            splits=cert.splits,
            path_times=t,
            path_states=Q,
        )

    def _pair_hits(self, pair: int) -> bool:
        """Whether a pair collides where the last `place` put the robot: coal's collision
        test, confirmed by its distance (not positive) as the check always has."""
        return self.pair_collides(pair) and self._mesh_distance(pair) <= 0.0

    def _smallest(
        self, Q, bound, columns: slice, bounds_only: bool = False, exact=None
    ) -> tuple[float, int]:
        """Smallest distance over the pairs `columns` on a collision-free grid: exact if
        below exact_below, else the smallest lower bound; and the number of mesh queries
        made. Branch and bound: pairs are taken from the lowest bound up until it passes
        the smallest distance found; each is first bounded by its convex hulls (a few
        microseconds; hulls hold the meshes, so their distance is a lower bound) and
        measured on the meshes (a hundred) only if that is below the smallest yet; where
        `exact` marks a bound as the mesh distance already (the certificate measured it),
        it is taken as it is. A checker with exact_below 0 only decides, as does
        `bounds_only`: the clearance is then the smallest bound."""
        bound = bound[:, columns]
        exact = np.zeros(bound.shape, bool) if exact is None else exact[:, columns]
        if self.exact_below <= 0.0 or bounds_only:
            return float(bound.min(initial=np.inf)), 0
        pair_index = np.arange(len(self.pair_a))[columns]
        k, p = np.nonzero(bound < self.exact_below)
        order = np.argsort(bound[k, p], kind="stable")
        best, queries, placed = np.inf, 0, -1
        unmeasured = bound.copy()
        for i in order:
            state, pair = int(k[i]), int(pair_index[p[i]])
            if bound[state, p[i]] >= min(best, self.exact_below):
                break
            unmeasured[state, p[i]] = np.inf
            if exact[state, p[i]]:
                best = min(best, float(bound[state, p[i]]))
                continue
            if state != placed:
                self.place(Q[state])
                placed = state
            if self._hull_distance(pair) >= best:
                continue
            best = min(best, self._mesh_distance(pair))
            queries += 1
        return min(best, float(unmeasured.min(initial=np.inf))), queries
