"""The collision model of one robot in one scene, and the scratch data its queries write.

Split as pinocchio splits Model and Data. A `CollisionModel` is built once per robot and
scene and never changes: the geometries, the pairs to check (robot-scene, then the robot's
own pairs the SRDF allows to collide) with their names, where each pair's sphere lower
bound comes from, and how far each pair can move per radian. A `CollisionData`, made from
it and cheap, holds what a query writes: the placed robot and coal's requests and results.
Each user keeps its own data and shares the model; the queries below take both.
`validation.CollisionChecker` holds one of each and is the state and path checker the
sampler, the optimizer and the final check use.

Geometry g < n_robot is the robot's collision geometry g, g >= n_robot the scene's object
g - n_robot. Pairs are index arrays, not pinocchio collision pairs: registered one at a
time, those made set-up quadratic in the number of objects.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import coal
import numpy as np
import pinocchio as pin

from . import hull_bounds, sdf
from .certificate import local_segment_motion, pair_weights
from .robot import Robot
from .scene import Scene
from .settings import (
    EXACT_BELOW,
    HULL_ITERATIONS,
    HULL_RELATIVE,
    HULL_TOLERANCE,
    WITNESS_DECIMALS,
)
from .shared import Recent


def _frozen(a) -> np.ndarray:
    a = np.array(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class CollisionModel:
    """What the collision queries of one robot in one scene read, fixed once built
    (`build`, or `collision_model` to share one)."""

    robot: Robot
    scene: Scene
    shapes: tuple[coal.ShapeBase, ...]  # per geometry: the robot's, then the scene's
    names: tuple[str, ...]  # per geometry; scene objects as "scene/<name>"
    scene_transforms: tuple[coal.Transform3s, ...]  # where each scene object is
    pair_a: np.ndarray  # (P,) each pair's first geometry, always the robot's...
    pair_b: np.ndarray  # ...and its second: scene pairs first, then the robot's own
    is_self: np.ndarray  # (P,) whether each pair is the robot against itself
    motion_weights: np.ndarray  # (P, dof) relative motion per radian (`pair_weights`)
    scene_pair_cell: np.ndarray  # each scene pair's (link, object) cell of sdf.link_bounds
    self_pair_group: np.ndarray  # each self pair's group of sphere pairs (self_link_pairs)

    @classmethod
    def build(cls, robot: Robot, scene: Scene) -> CollisionModel:
        """The model of `robot` among the objects of `scene`: every robot geometry against
        every object, then the robot's self-collision pairs."""
        gm = robot.collision_model
        n_robot, n_obj = gm.ngeoms, len(scene)
        scene_a = np.repeat(np.arange(n_robot), n_obj)
        scene_b = n_robot + np.tile(np.arange(n_obj), n_robot)
        own = np.array(robot.self_pairs, dtype=int).reshape(-1, 2)
        pairs = np.concatenate([np.stack([scene_a, scene_b], axis=1), own])
        pair_a, pair_b = pairs[:, 0].copy(), pairs[:, 1].copy()
        links = robot.geometry_links
        groups = robot.self_link_pairs
        is_self = pair_b < n_robot
        group = [
            groups.index((int(links[a]), int(links[b])))
            for a, b in zip(pair_a[is_self], pair_b[is_self], strict=True)
        ]
        return cls(
            robot,
            scene,
            tuple(g.geometry for g in gm.geometryObjects)
            + tuple(o.geometry for o in scene.objects),
            tuple(g.name for g in gm.geometryObjects)
            + tuple(f"scene/{o.name}" for o in scene.objects),
            tuple(o.transform for o in scene.objects),
            _frozen(pair_a),
            _frozen(pair_b),
            _frozen(is_self),
            _frozen(pair_weights(robot.motion_radii, pair_a, pair_b, n_robot)),
            _frozen(links[scene_a] * n_obj + scene_b - n_robot),
            _frozen(np.array(group, dtype=int)),
        )

    @property
    def geometry_model(self) -> pin.GeometryModel:
        """The robot's pinocchio collision model (scene objects are queried through coal)."""
        return self.robot.collision_model

    @cached_property
    def n_robot(self) -> int:
        """Number of robot geometries: indices below it are the robot's (pinocchio's
        attribute costs microseconds a read; every query reads it)."""
        return self.robot.collision_model.ngeoms

    @property
    def scene_pairs(self) -> slice:
        """The robot-scene pairs' columns (they come first)."""
        return slice(0, self.n_robot * len(self.scene))

    @property
    def own_pairs(self) -> slice:
        """The self-collision pairs' columns (after the scene pairs)."""
        return slice(self.n_robot * len(self.scene), len(self.pair_a))

    @cached_property
    def hull_shapes(self) -> tuple[coal.ShapeBase, ...]:
        """Per geometry a convex stand-in (`Robot.hulls`; a primitive as it is): unlike a
        mesh it has a signed distance with a meaningful direction in contact, and it bounds
        the mesh's distance from below."""
        hulls = self.robot.hulls + (None,) * len(self.scene)
        return tuple(s if h is None else h for s, h in zip(self.shapes, hulls, strict=True))

    @cached_property
    def hull_arrays(self) -> tuple:
        """The convex stand-ins as `hull_bounds` takes them (`hull_bounds.shape_arrays`),
        each robot geometry's parent joint and placement on it, and the scene objects'
        rotations and translations."""
        objects = self.geometry_model.geometryObjects
        parent = np.array([g.parentJoint for g in objects], dtype=np.int64)
        R = np.array([g.placement.rotation for g in objects]).reshape(-1, 3, 3)
        p = np.array([g.placement.translation for g in objects]).reshape(-1, 3)
        scene_R = np.array([o.rotation for o in self.scene.objects]).reshape(-1, 3, 3)
        scene_p = np.array([o.translation for o in self.scene.objects]).reshape(-1, 3)
        return hull_bounds.shape_arrays(self.hull_shapes), parent, R, p, scene_R, scene_p

    @cached_property
    def fixed_values(self) -> np.ndarray:
        """The held joints' values as an array (`Robot.fixed_values`)."""
        return np.array(self.robot.fixed_values, dtype=float)

    def pair_name(self, p: int) -> str:
        """The names of pair p's two geometries, "first - second"."""
        return f"{self.names[self.pair_a[p]]} - {self.names[self.pair_b[p]]}"

    def lower_bounds(self, Q: np.ndarray, near: float = EXACT_BELOW, placements=None) -> np.ndarray:
        """Lower bounds (S, P) on every pair's mesh distance at S states, from the spheres.

        Each link's ball (holding all its spheres) gives a first bound; only where that is
        below `near` are the link's spheres themselves measured. `placements`: the joint
        placements at Q, if already computed."""
        robot = self.robot
        spheres = robot.spheres
        if placements is None:
            placements = robot.joint_placements(Q)
        C = robot.points(placements, spheres.joint, spheres.center)  # (S, M, 3)
        joint, centre, radius = robot.link_balls
        L = robot.points(placements, joint, centre)  # (S, links, 3)
        S = len(C)
        per_link = np.empty((S, 0))
        if self.scene_pairs.stop:
            start, size = robot.sphere_runs
            per_link = sdf.link_bounds(
                C, spheres.radius, L, radius, start, size, *self.scene.primitive_arrays, float(near)
            ).reshape(S, -1)  # (S, links x objects)
        per_group = np.empty((S, 0))
        if self.own_pairs.stop > self.own_pairs.start:
            per_group = robot.self_distances(C, L, near)[0]
        return sdf.pair_bounds(
            per_link, self.scene_pair_cell, per_group, self.self_pair_group, spheres.padding
        )

    def segment_motion(
        self, Q: np.ndarray, placements=None, pairs: np.ndarray | None = None
    ) -> np.ndarray:
        """(S-1, P) bounds on each pair's relative motion over each segment of the polyline
        Q (m): `certificate.local_segment_motion`, the geometries' distances from the
        axes where each segment starts, at most the global `motion_weights`' bounds.
        `placements`: the joint placements at Q, if already computed; `pairs`: only these
        columns (the kernel's cost grows with the pairs, and a check needs the few that
        the global bound leaves short)."""
        robot = self.robot
        R, p = placements if placements is not None else robot.joint_placements(Q)
        own, centre, radius = robot.geometry_balls
        C = robot.points((R, p), own, centre)
        kind, axis = robot._chain[4], robot._chain[5]
        if pairs is None:  # an index copy, as for a subset: one set of array flags to compile
            pairs = np.arange(len(self.pair_a))
        pair_a, pair_b = self.pair_a[pairs], self.pair_b[pairs]
        return local_segment_motion(
            np.ascontiguousarray(Q, dtype=float), C, R, p, kind, axis, radius,
            robot.motion_radii, pair_a, pair_b, self.n_robot,
        )  # fmt: skip

    def create_data(self) -> CollisionData:
        """Fresh scratch data for this model's queries."""
        return CollisionData(self)


class CollisionData:
    """Scratch space of one user of a CollisionModel: where the last `place` put the robot
    (pinocchio's data and geometry data) and coal's requests and results, reused by every
    query."""

    def __init__(self, model: CollisionModel):
        robot_data = model.robot.create_data()
        self.data: pin.Data = robot_data.data
        self.geometry_data: pin.GeometryData = robot_data.geometry_data
        self.transforms: dict[int, coal.Transform3s] = {}  # robot geometries' since `place`
        self.hull_request = coal.DistanceRequest()
        self.hull_request.enable_signed_distance = True
        self.hull_result = coal.DistanceResult()
        self.distance_request = coal.DistanceRequest()
        self.distance_result = coal.DistanceResult()
        self.collision_request = coal.CollisionRequest()
        self.collision_result = coal.CollisionResult()


_shared: Recent[CollisionModel] = Recent()


def collision_model(robot: Robot, scene: Scene) -> CollisionModel:
    """The model of `robot` in `scene`, built once and shared: the planner, its last
    resorts, the refinement and the timing of one problem check the same objects. Both
    are immutable values, known here by identity; the SHARED_MODELS most recent are kept
    (a kept model holds its robot and scene, so their identities stay theirs)."""
    return _shared.get((id(robot), id(scene)), lambda: CollisionModel.build(robot, scene))


def place(model: CollisionModel, data: CollisionData, q: np.ndarray) -> None:
    """Put every robot geometry where arm configuration q holds it."""
    robot = model.robot
    configuration = robot.full_configuration(q)
    pin.updateGeometryPlacements(
        robot.model, data.data, model.geometry_model, data.geometry_data, configuration
    )
    data.transforms.clear()


def _transform(model: CollisionModel, data: CollisionData, g: int) -> coal.Transform3s:
    """Where geometry g is: a robot geometry where the last `place` put it."""
    if g >= model.n_robot:
        return model.scene_transforms[g - model.n_robot]
    placed = data.transforms.get(g)
    if placed is None:
        placed = data.transforms[g] = coal.Transform3s(data.geometry_data.oMg[g])
    return placed


def _placed(model: CollisionModel, data: CollisionData, pair: int, hulls: bool = False):
    """(shape, transform) of both sides of a pair where the last `place` put the robot;
    robot meshes as their convex hulls when `hulls`."""
    a, b = int(model.pair_a[pair]), int(model.pair_b[pair])
    shapes = model.hull_shapes if hulls else model.shapes
    return shapes[a], _transform(model, data, a), shapes[b], _transform(model, data, b)


def mesh_distance(model: CollisionModel, data: CollisionData, pair: int) -> float:
    """Exact mesh distance of one pair where the last `place` put the robot."""
    result = data.distance_result
    result.clear()
    return float(coal.distance(*_placed(model, data, pair), data.distance_request, result))


def _hull_query(model: CollisionModel, data: CollisionData, pair: int):
    """coal's signed distance between the pair's convex stand-ins, and its result."""
    result = data.hull_result
    result.clear()
    placed = _placed(model, data, pair, hulls=True)
    return coal.distance(*placed, data.hull_request, result), result


def hull_lower_bounds(
    model: CollisionModel, data: CollisionData, Q: np.ndarray, state: np.ndarray, pair: np.ndarray
) -> np.ndarray:
    """Lower bounds (E,) on the convex stand-ins' distance of each entry's pair at arm
    configuration Q[state] (`hull_bounds`: compiled, one call for every entry; a bound of
    at most 0 bounds nothing). A shape it does not take is measured by coal (the robot
    placed once per state), whose signed distance of the hulls is the bound then; callers
    place the robot again before an exact query."""
    state, pair = np.asarray(state, dtype=np.int64), np.asarray(pair, dtype=np.int64)
    if not state.size:
        return np.empty(0)
    shapes, joint, R0, p0, scene_R, scene_p = model.hull_arrays
    out = hull_bounds.lower_bounds(
        np.ascontiguousarray(Q, dtype=float), model.fixed_values, state, pair,
        model.robot._chain, joint, R0, p0, scene_R, scene_p, model.pair_a, model.pair_b,
        *shapes, (HULL_TOLERANCE, HULL_RELATIVE, HULL_ITERATIONS),
    )  # fmt: skip
    placed = -1
    for e in np.flatnonzero(np.isnan(out)).tolist():
        if state[e] != placed:
            placed = int(state[e])
            place(model, data, Q[placed])
        out[e] = hull_distance(model, data, int(pair[e]))
    return out


def hull_distance(model: CollisionModel, data: CollisionData, pair: int) -> float:
    """Signed distance of a pair's convex hulls where the last `place` put the robot: a
    lower bound on the meshes' distance."""
    return float(_hull_query(model, data, pair)[0])


def witness(
    model: CollisionModel, data: CollisionData, q: np.ndarray, pair: int
) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """Signed distance of a pair through convex hulls at q, its witness points on both
    sides (world) and the unit normal from the first geometry towards the second: moving
    the first point along -normal (or the second along +normal) separates them."""
    place(model, data, q)
    d, result = _hull_query(model, data, pair)
    n = np.asarray(result.normal, dtype=float)
    n = n / max(np.linalg.norm(n), 1e-12)
    p1, p2 = result.getNearestPoint1(), result.getNearestPoint2()
    # coal's GJK/EPA answers vary by ~1e-11 with the queries made before in the process;
    # rounded to 10 micrometres, a plan does not depend on what was planned before it
    return tuple(np.round(x, WITNESS_DECIMALS) for x in (float(d), p1, p2, n))


def collides(model: CollisionModel, data: CollisionData, pair: int) -> bool:
    """coal's exact collision test of one pair where the last `place` put the robot."""
    result = data.collision_result
    result.clear()
    coal.collide(*_placed(model, data, pair), data.collision_request, result)
    return result.isCollision()


def hits(model: CollisionModel, data: CollisionData, pair: int) -> bool:
    """Whether a pair collides where the last `place` put the robot, as the dense check
    decides it: coal's collision test, confirmed by its distance (not positive)."""
    return collides(model, data, pair) and mesh_distance(model, data, pair) <= 0.0


def first_collision(
    model: CollisionModel, data: CollisionData, Q: np.ndarray, near: float = EXACT_BELOW
) -> tuple[int, int] | None:
    """A colliding (state, pair) among states Q (S, dof), or None when all are free.

    Pairs whose sphere bound (`lower_bounds` with `near`) is positive are clear; the others
    are tested exactly by coal, the state of the most penetrating bound first (the likeliest
    collision is found soonest), and the first colliding pair found is returned."""
    bounds = model.lower_bounds(Q, near=near)
    flagged = bounds <= 0.0
    rows = np.flatnonzero(flagged.any(axis=1))
    for k in rows[np.argsort(bounds[rows].min(axis=1))]:
        place(model, data, Q[k])
        for p in np.flatnonzero(flagged[k]):
            if collides(model, data, p):
                return int(k), int(p)
    return None
