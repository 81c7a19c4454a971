"""The dense exact check: robot collision meshes against the scene and against themselves.

A trajectory passes only if every state of a dense grid (joint step at most `max_step` rad
between neighbours) is collision-free, within limits, and the ends meet start and goal.
Every grid state is checked. The body spheres cover the collision meshes, so a sphere
distance (less the stated padding) is a lower bound on the mesh distance of each pair;
pairs whose bound is positive are clear, and the rest are measured exactly by coal on the
meshes. The smallest clearance is exact when below `exact_below`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from . import collision
from .certificate import (
    MAX_SPLITS,
    certify,
    inherited_bounds,
    segment_ends,
    segment_motion,
    short_pairs,
    uncertified,
)
from .collision import EXACT_BELOW
from .optimizer.clock import is_past
from .robot import Robot
from .scene import Scene
from .settings import CHECK_LIMIT_TOL as LIMIT_TOL
from .settings import CHECK_MAX_STATES as MAX_STATES
from .settings import CHECK_MIN_STATES as MIN_STATES
from .settings import ENDPOINT_TOL, REFINE_MAX_SPLITS, VERDICT_STRIDE
from .trajectory import Trajectory


@dataclass(frozen=True)
class Clearances:
    """How far the robot stays from the scene and from itself (m), on a checked path."""

    min_clearance: float  # smallest robot-scene distance at the vertices: exact below
    min_self_clearance: float  # EXACT_BELOW (else the smallest lower bound)
    certified_clearance: float = np.nan  # lower bound over the continuous motion
    certified_self_clearance: float = np.nan
    exact_queries: int = 0  # mesh distances the measurement computed

    @classmethod
    def unknown(cls) -> Clearances:
        return cls(np.nan, np.nan)


@dataclass(frozen=True)
class ValidationReport:
    """Outcome of the dense check; `reason` says why when `ok` is false.

    The clearances of a certified path are a report, not part of the verdict: they are
    measured (branch and bound on exact mesh distances, a few to a few tens of ms) on the
    first read of `clearances` or of one of its fields, not while planning. A report
    pickled or copied is measured first."""

    ok: bool
    reason: str
    states: int  # grid states checked
    exact_queries: int  # pair distances the verdict computed with coal on the meshes
    collision_time: float | None = None
    collision_pair: int | None = None  # index into CollisionChecker's pairs
    collisions: tuple[tuple[float, int], ...] = ()  # (time, pair) opening each colliding run
    splits: int = 0  # states the certificate added between grid states
    timed_out: bool = False  # the deadline ended the check undecided
    path_times: np.ndarray | None = None  # the certified polyline: its vertices' times...
    path_states: np.ndarray | None = None  # ...and configurations (linear in between)
    vertex_bounds: np.ndarray | None = field(default=None, repr=False, compare=False)
    checked_by: object = field(default=None, repr=False, compare=False)  # CollisionModel
    measured: Clearances | Callable[[], Clearances] = field(
        default_factory=Clearances.unknown, repr=False, compare=False
    )

    @property
    def clearances(self) -> Clearances:
        """The path's clearances, measured now if not yet."""
        if callable(self.measured):
            object.__setattr__(self, "measured", self.measured())
        return self.measured

    @property
    def min_clearance(self) -> float:
        """Smallest robot-scene distance at the checked states (m): exact below
        EXACT_BELOW on a passing path (`Clearances`)."""
        return self.clearances.min_clearance

    @property
    def min_self_clearance(self) -> float:
        """Smallest robot-robot distance at the checked states (m)."""
        return self.clearances.min_self_clearance

    @property
    def certified_clearance(self) -> float:
        """Certified lower bound on the robot-scene distance over the motion (m)."""
        return self.clearances.certified_clearance

    @property
    def certified_self_clearance(self) -> float:
        """Certified lower bound on the robot-robot distance over the motion (m)."""
        return self.clearances.certified_self_clearance

    def __getstate__(self) -> dict:
        self.clearances  # noqa: B018  (measured before it leaves this process)
        return {**self.__dict__, "checked_by": None}

    def inheritable_by(self, model) -> bool:
        """Whether a later check by `model` may start from this report's vertex bounds: it
        judged a polyline with the same model (robot and scene) and kept them."""
        return (
            self.checked_by is model
            and self.vertex_bounds is not None
            and self.path_states is not None
        )


def _failure(reason: str, states: int = 0, at: float | None = None) -> ValidationReport:
    return ValidationReport(False, reason, states, 0, at)


def _timed_out(
    states: int, queries: int, reason: str = "time limit reached during the check"
) -> ValidationReport:
    """An undecided report: the deadline passed before the check could decide."""
    return ValidationReport(False, reason, states, queries, timed_out=True)


def _from_model(name: str, doc: str) -> property:
    return property(lambda self: getattr(self.model, name), doc=doc)


class CollisionChecker:
    """The state and path checker of one robot in one scene, for the sampler, the optimizer
    and the final check: a shared `CollisionModel` (`collision.collision_model`) and this
    checker's own `CollisionData`. `exact_below` (m): clearances below it are made exact on
    a passing path; 0 only decides."""

    def __init__(self, robot: Robot, scene: Scene, exact_below: float = EXACT_BELOW):
        self.model = collision.collision_model(robot, scene)
        self.data = self.model.create_data()
        self.exact_below = exact_below

    robot = _from_model("robot", "The robot checked.")
    scene = _from_model("scene", "The scene it is checked against.")
    geometry_model = _from_model("geometry_model", "The robot's pinocchio collision model.")
    n_robot = _from_model("n_robot", "Number of robot geometries (`CollisionModel`).")
    pair_a = _from_model("pair_a", "(P,) each pair's first geometry, the robot's.")
    pair_b = _from_model("pair_b", "(P,) each pair's second geometry.")
    is_self = _from_model("is_self", "(P,) whether each pair is the robot against itself.")
    scene_pairs = _from_model("scene_pairs", "The robot-scene pairs' columns (first).")
    own_pairs = _from_model("own_pairs", "The self-collision pairs' columns (after).")
    motion_weights = _from_model("motion_weights", "(P, dof) `certificate.pair_weights`.")

    def lower_bounds(self, Q: np.ndarray, near: float = EXACT_BELOW, placements=None) -> np.ndarray:
        """Sphere lower bounds (S, P) on every pair's mesh distance at S states
        (`CollisionModel.lower_bounds`; `placements`: the joint placements at Q, if known)."""
        return self.model.lower_bounds(Q, near, placements)

    def pair_name(self, p: int) -> str:
        """The names of pair p's two geometries, "first - second"."""
        return self.model.pair_name(p)

    def place(self, q: np.ndarray) -> None:
        """Put every robot geometry where arm configuration q holds it."""
        collision.place(self.model, self.data, q)

    def mesh_distance(self, pair: int) -> float:
        """Exact mesh distance of one pair where the last `place` put the robot."""
        return collision.mesh_distance(self.model, self.data, pair)

    def hull_distance(self, pair: int) -> float:
        """Convex hulls' signed distance of one pair where the last `place` put the robot:
        a lower bound on the meshes' distance."""
        return collision.hull_distance(self.model, self.data, pair)

    def hull_bounds(self, Q: np.ndarray, state: np.ndarray, pair: np.ndarray) -> np.ndarray:
        """Lower bounds on the convex hulls' distance of entries (state, pair) at arm
        configurations Q[state], in one compiled call (`collision.hull_lower_bounds`;
        entries in state order are fastest). A positive one bounds the meshes' distance."""
        return collision.hull_lower_bounds(self.model, self.data, Q, state, pair)

    def pair_collides(self, pair: int) -> bool:
        """coal's exact collision test of one pair where the last `place` put the robot."""
        return collision.collides(self.model, self.data, pair)

    def pair_hits(self, pair: int) -> bool:
        """A collision as the dense check decides it (`collision.hits`), where the last
        `place` put the robot."""
        return collision.hits(self.model, self.data, pair)

    def pair_distances(self, q: np.ndarray, pairs: np.ndarray) -> np.ndarray:
        """Exact mesh distances of the given collision pairs at arm configuration q."""
        self.place(q)
        return np.array([self.mesh_distance(p) for p in pairs])

    def witness(self, q: np.ndarray, pair: int) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
        """Signed distance, witness points and normal of a pair at q (`collision.witness`)."""
        return collision.witness(self.model, self.data, q, pair)

    def first_collision(self, Q: np.ndarray, near: float = EXACT_BELOW) -> tuple[int, int] | None:
        """A colliding (state, pair) among states Q, or None (`collision.first_collision`)."""
        return collision.first_collision(self.model, self.data, Q, near)

    def state_is_free(self, q: np.ndarray) -> tuple[bool, str]:
        """Exact check of one state against the scene and itself, with the offending pair."""
        hit = self.first_collision(np.asarray(q)[None], near=0.0)
        return (True, "") if hit is None else (False, self.pair_name(hit[1]))

    def dense_grid(
        self, trajectory: Trajectory, max_step: float | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """Times on [0, 1] and the states of `trajectory` (callable t -> (len(t), dof))
        there, with joint steps of at most max_step (default: the robot's `check_step`);
        OverflowError past MAX_STATES."""
        if max_step is None:
            max_step = self.robot.check_step
        n = MIN_STATES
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
        trajectory: Trajectory,
        max_step: float | None = None,
        collect: int = 1,
        deadline: float | None = None,
        ends: tuple[np.ndarray, np.ndarray] | None = None,
        max_splits: int = MAX_SPLITS,
        reference: ValidationReport | None = None,
        deepest_first: bool = False,
        witnesses: Sequence[tuple[float, int]] = (),
    ) -> ValidationReport:
        """Validate a trajectory on [0, 1]: `check_path` of its dense grid, the polyline
        whose vertices are at most `max_step` rad apart (default: the robot's
        `check_step`; the path a user executes, written to the trajectory file). The
        trajectory is a `Trajectory`: callable (t, order=0) -> (len(t), dof), with `start`
        and `goal`. It must meet `ends`, the problem's start and goal; without `ends`, its
        own `start` and `goal` are taken for them. Past `deadline`, nothing is checked:
        the report is undecided (`timed_out`)."""
        if is_past(deadline):
            return ValidationReport(
                False, "time limit reached before the check", 0, 0, timed_out=True
            )
        try:
            t, Q = self.dense_grid(trajectory, max_step)
        except OverflowError as exc:
            return _failure(str(exc))
        start, goal = ends if ends is not None else (trajectory.start, trajectory.goal)
        return self.check_path(
            t, Q, start, goal, collect, deadline, max_splits, reference, deepest_first, witnesses
        )

    def verdict(
        self,
        trajectory: Trajectory,
        ends: tuple[np.ndarray, np.ndarray] | None = None,
        deadline: float | None = None,
        max_splits: int = REFINE_MAX_SPLITS,
        witnesses: Sequence[tuple[float, int]] = (),
    ) -> ValidationReport:
        """`check` of a candidate that may simply be refused (a refinement's shrink, a path
        found by another planner tried as it is): only the verdict counts, so a collision
        is refused at the deepest state first, and a path the certificate cannot settle
        within `max_splits` bisections (it grazes an obstacle) is refused rather than
        settled at any cost (REFINE_MAX_SPLITS for a shrink, TRIAL_MAX_SPLITS for a
        path tried as it is). `witnesses`, (time, pair) where like candidates collided,
        are tested first (see `check_path`)."""
        return self.check(
            trajectory, deadline=deadline, ends=ends, max_splits=max_splits,
            deepest_first=True, witnesses=witnesses,
        )  # fmt: skip

    def check_path(
        self,
        t: np.ndarray,
        Q: np.ndarray,
        start: np.ndarray,
        goal: np.ndarray,
        collect: int = 1,
        deadline: float | None = None,
        max_splits: int = MAX_SPLITS,
        reference: ValidationReport | None = None,
        deepest_first: bool = False,
        witnesses: Sequence[tuple[float, int]] = (),
    ) -> ValidationReport:
        """Validate the polyline through states Q (S, 7) at times t, linear in between: it
        meets start and goal, its vertices are within the limits (so is every state between
        them), and its continuous motion is certified collision-free (`certificate`).

        Pairs whose sphere bound is positive at a vertex are clear there; so are those whose
        convex hulls are apart (that distance is then their bound); the others are tested
        on the meshes. On collision, the first state and pair of up to `collect`
        separate colliding runs of vertices are reported (the optimizer turns each into a
        correction term); a collision between vertices is found by the certificate's
        bisection. On success the report measures its clearances when first read: the
        smallest at the vertices are made exact where below the checker's `exact_below`
        (pairs measured from the lowest bound up until the bound passes the smallest
        distance found: branch and bound, the bounds being lower bounds), beside the
        certified lower bound over the motion. Past `deadline` (a time.perf_counter()
        value) the certificate stops undecided (`timed_out`); `max_splits` bounds its
        bisections (`certificate.certify`).

        A `reference`, the report of a polyline near this one judged by the same model
        (the certified path a timing follows within a millimetre), lends its vertex
        bounds (`certificate.inherited_bounds`): spheres are measured only at the states
        where the inherited bounds neither clear every pair nor certify both segments.

        `deepest_first` (for a caller that needs only the verdict): the states are tested
        from the deepest sphere penetration up, not in time order, and the first collision
        found is reported, which need not be the earliest. The verdict is the same; a
        candidate that collides is refused sooner. So it is with `witnesses`, (time, pair)
        where earlier candidates collided, the latest first: the vertex nearest each time
        is tested on that pair's meshes before anything else (a refinement's shrinks of one
        plan mostly run into the same obstacle at about the same time)."""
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
        for when, p in reversed(witnesses):
            k = min(int(np.searchsorted(t, when)), len(t) - 1)
            if k and when - t[k - 1] < t[k] - when:
                k -= 1
            self.place(Q[k])
            if self.pair_hits(p):
                return self._collision_report(t, k, p, 0, None)
        tested = np.zeros(len(Q), bool)  # states already found clear on the meshes
        if deepest_first and len(Q) > 2 * VERDICT_STRIDE:
            # every VERDICT_STRIDE-th state first: a refused candidate mostly collides over a
            # run of states, and one of them refuses it at a fraction of the spheres' cost
            # (and of the placements': only those states' are needed to refuse it)
            k, p = self._deepest_hit(Q[::VERDICT_STRIDE], deadline)
            if k is not None:
                return self._collision_report(t, k * VERDICT_STRIDE, p, 0, None)
            if is_past(deadline):
                return _timed_out(len(Q), 0)
            tested[::VERDICT_STRIDE] = True  # the same unclear pairs below: not tested again
        placements = robot.joint_placements(Q)  # for the motion bounds and the spheres
        # the vertices first: one that collides needs no local motion bound, and the
        # spheres are measured below the global one, which is at least the local one
        reach = segment_motion(Q, self.motion_weights)
        if reference is None or not reference.inheritable_by(self.model):
            bound = self.lower_bounds(Q, max(self.exact_below, reach.max(initial=0.0)), placements)
        else:
            bound = self._inherited_bounds(Q, reach, reference, placements)
        queries = 0
        hits: list[tuple[int, int]] = []  # (state, pair) opening each run of colliding states
        last_hit, going = -2, -1  # the last colliding state, and its pair
        order = np.flatnonzero((bound <= 0.0).any(axis=1))
        hulled = np.zeros(bound.shape, bool)
        if deepest_first:
            order = order[np.argsort(bound[order].min(axis=1), kind="stable")]
            collect = 1
        row, pair = np.nonzero(bound[order] <= 0.0)  # hulls hold the meshes: apart if positive
        state = order[row]
        if is_past(deadline):
            return _timed_out(len(Q), queries)
        hull = self.hull_bounds(Q, state, pair)
        queries += state.size
        apart = hull > 0.0
        bound[state[apart], pair[apart]] = hull[apart]
        hulled[state[apart], pair[apart]] = True
        for k in order:
            unclear = np.flatnonzero(bound[k] <= 0.0)  # pairs the hulls did not clear
            if not unclear.size or tested[k]:
                continue
            if is_past(deadline):
                return _timed_out(len(Q), queries)
            self.place(Q[k])
            if k == last_hit + 1 and bound[k, going] <= 0.0 and self.pair_collides(going):
                last_hit = k  # the run goes on (only its first state needs confirming)
                continue
            hit = next((p for p in unclear.tolist() if self.pair_hits(p)), None)
            if hit is not None:
                if k > last_hit + 1:
                    hits.append((int(k), int(hit)))
                last_hit, going = k, hit
                if len(hits) >= collect:
                    break
        if hits:
            return self._collision_report(t, *hits[0], queries, bound, hits)

        def local() -> np.ndarray:
            return self.model.segment_motion(Q, placements)

        short = short_pairs(bound, reach)
        if is_past(deadline):
            return _timed_out(len(Q), queries)
        move, report_move = reach, local  # the local bound in full is for the report
        if short.size:  # the local bound where the global one leaves a pair short
            move = reach.copy()
            move[:, short] = self.model.segment_motion(Q, placements, short)
        cert = certify(self, t, Q, bound, move, deadline, max_splits, hulled, report_move)
        queries += cert.exact_queries
        if cert.timed_out:
            return _timed_out(len(Q), queries, cert.reason)
        if not cert.ok:
            p = cert.collision_pair
            return ValidationReport(
                False,
                f"{cert.reason} under the continuous certificate",
                len(Q),
                queries,
                cert.collision_time,
                p,
                ((cert.collision_time, p),),
                splits=cert.splits,
                measured=self._bounded(bound),
            )

        def measure() -> Clearances:
            certified, certified_self, bounds, exact = cert.measure()
            clear, n1 = self._smallest(Q, bounds, self.scene_pairs, exact)
            clear_self, n2 = self._smallest(Q, bounds, self.own_pairs, exact)
            return Clearances(clear, clear_self, certified, certified_self, n1 + n2)

        return ValidationReport(
            True,
            "",
            len(Q),
            queries,
            splits=cert.splits,
            path_times=t,
            path_states=Q,
            vertex_bounds=cert.vertex_bounds,
            checked_by=self.model,
            measured=measure,
        )

    def _deepest_hit(
        self, Q: np.ndarray, deadline: float | None = None
    ) -> tuple[int | None, int | None]:
        """A colliding (state, pair) among the states Q, tested from the deepest sphere
        penetration up (the spheres, then the hulls, then the meshes), or (None, None);
        (None, None) also once `deadline` passes."""
        bound = self.lower_bounds(Q, self.exact_below)
        order = np.flatnonzero((bound <= 0.0).any(axis=1))
        order = order[np.argsort(bound[order].min(axis=1), kind="stable")]
        row, pair = np.nonzero(bound[order] <= 0.0)
        hull = self.hull_bounds(Q, order[row], pair)
        bound[order[row], pair] = np.maximum(bound[order[row], pair], hull)
        for k in order.tolist():
            unclear = np.flatnonzero(bound[k] <= 0.0)
            if not unclear.size:
                continue
            if is_past(deadline):
                break
            self.place(Q[k])
            hit = next((p for p in unclear.tolist() if self.pair_hits(p)), None)
            if hit is not None:
                return int(k), int(hit)
        return None, None

    def _collision_report(
        self, t, k: int, p: int, queries: int, bound: np.ndarray | None, hits=None
    ) -> ValidationReport:
        """The failure of the dense check at state k, pair p (of `hits`, the (state, pair)
        opening each colliding run found); `bound`, the sphere bounds at the states
        (None: not measured), gives its clearances before k."""
        what = "self-collision" if self.is_self[p] else "collision"
        return ValidationReport(
            False,
            f"{what} at t={t[k]:.3f} ({self.pair_name(p)}) under the dense mesh check",
            k,
            queries,
            float(t[k]),
            p,
            tuple((float(t[i]), j) for i, j in (hits or [(k, p)])),
            measured=Clearances.unknown() if bound is None else self._bounded(bound[:k]),
        )

    def _inherited_bounds(
        self, Q: np.ndarray, move: np.ndarray, reference: ValidationReport, placements
    ) -> np.ndarray:
        """Lower bounds (S, P) at the vertices Q: those inherited from `reference`, which
        lends them (`ValidationReport.inheritable_by`), and the spheres' at the states
        where those do not do: a pair not clear, or a segment not certified. (Inherited
        bounds pay where they spare exact queries: on a timed path, within a millimetre of
        its plan, a check took 0.8 of the time at the median of six sample problems; on a
        path a refinement or an optimizer step moved, nearly every state needed the
        spheres again, and inheriting cost more than it spared.) `move`: the segments'
        motion bounds (S - 1, P), the global ones (`certificate.segment_motion`: the local
        ones in full took the same time, 0.961 of it per problem at the median on every
        10th sample problem's timing); `placements`: the joint placements at Q."""
        near = max(self.exact_below, float(move.max(initial=0.0)))
        bound = inherited_bounds(
            reference.path_states, reference.vertex_bounds, Q, self.motion_weights, move
        )
        short = uncertified(bound[:-1], bound[1:], move)
        need = (bound <= 0.0).any(axis=1) | segment_ends(short.any(axis=1))
        if need.any():
            R, p = placements
            spheres = self.lower_bounds(Q[need], near, (R[need], p[need]))
            bound[need] = np.maximum(bound[need], spheres)
        return bound

    def _bounded(self, bound: np.ndarray) -> Clearances:
        """The smallest sphere lower bounds (S, P) of the scene and own pairs."""
        return Clearances(
            float(bound[:, self.scene_pairs].min(initial=np.inf)),
            float(bound[:, self.own_pairs].min(initial=np.inf)),
        )

    def _smallest(self, Q, bound, columns: slice, exact=None) -> tuple[float, int]:
        """Smallest distance over the pairs `columns` on a collision-free grid: exact if
        below exact_below, else the smallest lower bound; and the number of mesh queries
        made. Branch and bound: pairs are taken from the lowest bound up until it passes
        the smallest distance found; each is first bounded by its convex hulls (a few
        microseconds; hulls hold the meshes, so their distance is a lower bound) and
        measured on the meshes (a hundred) only if that is below the smallest yet; where
        `exact` marks a bound as the mesh distance already (the certificate measured it),
        it is taken as it is. A checker with exact_below 0 only decides: the clearance is
        then the smallest bound."""
        bound = bound[:, columns]
        exact = np.zeros(bound.shape, bool) if exact is None else exact[:, columns]
        if self.exact_below <= 0.0:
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
            if self.hull_distance(pair) >= best:
                continue
            best = min(best, self.mesh_distance(pair))
            queries += 1
        return min(best, float(unmeasured.min(initial=np.inf))), queries
