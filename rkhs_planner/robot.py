"""The Panda arm: an immutable kinematic model with body spheres, and reusable scratch data.

Pinocchio does the kinematics. The optimizer sees the robot as a set of body points
(sphere centres, covering the collision meshes) whose positions and positional
Jacobians are needed for many configurations at once.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from pathlib import Path

import coal
import example_robot_data
import numpy as np
import pinocchio as pin

from . import chain, sdf
from .body_spheres import DEFAULT_SPHERES, BodySpheres, load_spheres
from .errors import PlanningInputError
from .settings import CHECK_MAX_STEP

ARM_JOINTS = tuple(f"panda_joint{i}" for i in range(1, 8))
FINGER_JOINTS = ("panda_finger_joint1", "panda_finger_joint2")
DEFAULT_FINGER = 0.04
# The Panda's joint limits from Franka's datasheet (Franka Control Interface documentation,
# "Robot and interface specifications", limits in joint space), joints 1 to 7; its velocity
# limits come with the URDF (Robot.velocity_limit).
PANDA_ACCELERATION_LIMIT = np.array([15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0])  # rad/s^2
PANDA_JERK_LIMIT = np.array([7500.0, 3750.0, 5000.0, 6250.0, 7500.0, 10000.0, 10000.0])  # rad/s^3


@dataclass
class RobotData:
    """Scratch space for one thread: pinocchio data and geometry data, reused across calls."""

    data: pin.Data
    geometry_data: pin.GeometryData | None = None


@dataclass(frozen=True)
class Robot:
    """An arm seen through its body spheres: a pinocchio model whose first `dof` joints are
    planned and whose remaining joints are held at `fixed_values`.

    For the Panda those are the two fingers (MotionBenchMaker holds them at 0.065, beyond
    the URDF limit of 0.04, which pinocchio accepts). `acceleration_limit` (rad/s^2) and
    `jerk_limit` (rad/s^3) of the planned joints are what a motion is timed under; None for
    a robot whose description has none. `check_step` (rad, m for a prismatic joint): the
    largest joint step between neighbouring states of the checked polyline
    (settings.CHECK_MAX_STEP).
    """

    model: pin.Model
    collision_model: pin.GeometryModel
    visual_model: pin.GeometryModel
    spheres: BodySpheres
    joint_names: tuple[str, ...]
    fixed_values: tuple[float, ...] = ()
    self_pairs: tuple[tuple[int, int], ...] = field(default=())
    name: str = ""
    acceleration_limit: np.ndarray | None = None
    jerk_limit: np.ndarray | None = None
    check_step: float = CHECK_MAX_STEP

    @property
    def finger(self) -> float:
        """The Panda's finger opening (the first held joint)."""
        return self.fixed_values[0] if self.fixed_values else float("nan")

    @property
    def dof(self) -> int:
        """Number of planned joints."""
        return len(self.joint_names)

    @cached_property
    def lower(self) -> np.ndarray:
        """Lower position limits of the planned joints (rad or m)."""
        return self.model.lowerPositionLimit[: self.dof].copy()

    @cached_property
    def upper(self) -> np.ndarray:
        """Upper position limits of the planned joints (rad or m)."""
        return self.model.upperPositionLimit[: self.dof].copy()

    @cached_property
    def velocity_limit(self) -> np.ndarray:
        """Velocity limits of the planned joints, from the model (the URDF)."""
        return self.model.velocityLimit[: self.dof].copy()

    def timing_limits(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The velocity, acceleration and jerk limits a motion of this robot is timed under;
        PlanningInputError for a robot without acceleration or jerk limits."""
        if self.acceleration_limit is None or self.jerk_limit is None:
            raise PlanningInputError(
                f"robot {self.name!r} has no acceleration and jerk limits to time a motion by"
            )
        return self.velocity_limit, self.acceleration_limit, self.jerk_limit

    def create_data(self) -> RobotData:
        """Fresh scratch data for one thread."""
        return RobotData(self.model.createData(), pin.GeometryData(self.collision_model))

    def full_configuration(self, q: np.ndarray) -> np.ndarray:
        """Append the held joints to planned configurations: (..., dof) -> (..., nq)."""
        q = np.asarray(q, dtype=float)
        out = np.empty(q.shape[:-1] + (q.shape[-1] + len(self.fixed_values),))
        out[..., : q.shape[-1]] = q
        out[..., q.shape[-1] :] = self.fixed_values
        return out

    @cached_property
    def _chain(self) -> tuple[np.ndarray, ...]:
        """The model's joints as arrays for `chain.placements`: configuration index,
        parent, fixed placement (R0, p0), kind and unit axis (index 0: the world)."""
        nj = self.model.njoints
        iq, parent, kind = np.zeros(nj, np.int64), np.zeros(nj, np.int64), np.zeros(nj, np.int64)
        R0, p0, axis = np.tile(np.eye(3), (nj, 1, 1)), np.zeros((nj, 3)), np.zeros((nj, 3))
        for j in range(1, nj):
            joint = self.model.joints[j]
            name = joint.shortname()
            if name.endswith("Unaligned"):
                axis[j] = np.asarray(joint.extract().axis, dtype=float)
            elif name[-1] in "XYZ" and name[-2] in "RP":
                axis[j] = np.eye(3)["XYZ".index(name[-1])]
            else:
                raise NotImplementedError(f"batched kinematics does not handle {name}")
            prismatic = not ("Revolute" in name or name[-2] == "R")
            kind[j] = chain.PRISMATIC if prismatic else chain.REVOLUTE
            iq[j], parent[j] = joint.idx_q, self.model.parents[j]
            M = self.model.jointPlacements[j]
            R0[j], p0[j] = M.rotation, M.translation
        return iq, parent, R0, p0, kind, axis

    def joint_placements(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World rotations (S, nj, 3, 3) and translations (S, nj, 3) of all joints for S
        arm configurations at once (`chain.placements`: pinocchio has no batched call)."""
        Qf = self.full_configuration(np.atleast_2d(Q))
        return chain.placements(np.ascontiguousarray(Qf), *self._chain)

    @staticmethod
    def points(placements, joint: np.ndarray, local: np.ndarray) -> np.ndarray:
        """World positions (S, k, 3) of points `local` (k, 3) fixed to joints `joint`."""
        R, p = placements
        return chain.points(R, p, np.asarray(joint, dtype=np.int64), np.asarray(local, dtype=float))

    def sphere_centers(self, Q: np.ndarray) -> np.ndarray:
        """World positions (S, M, 3) of all sphere centres for S arm configurations."""
        return self.points(self.joint_placements(Q), self.spheres.joint, self.spheres.center)

    @cached_property
    def link_balls(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per sphere link: parent joint, centre in that joint's frame, and the radius of a
        ball that holds all of the link's spheres (for culling far link pairs)."""
        _, sphere_link = self.sphere_links
        joint, centre, radius = [], [], []
        for k in range(sphere_link.max() + 1):
            mine = sphere_link == k
            c = self.spheres.center[mine].mean(axis=0)
            offset = np.linalg.norm(self.spheres.center[mine] - c, axis=1)
            reach = offset + self.spheres.radius[mine]
            joint.append(self.spheres.joint[mine][0])
            centre.append(c)
            radius.append(reach.max())
        return np.array(joint), np.array(centre), np.array(radius)

    def sphere_jacobians(self, q: np.ndarray, index: np.ndarray) -> np.ndarray:
        """Positional Jacobians (k, 3, 7) of spheres `index` at one arm configuration q."""
        index = np.atleast_1d(index)
        return self.sphere_jacobians_at(np.broadcast_to(q, (index.size, self.dof)), index)

    def sphere_jacobians_at(self, Q: np.ndarray, index: np.ndarray) -> np.ndarray:
        """Positional Jacobians (k, 3, 7) of sphere index[i] at arm configuration Q[i].

        The Jacobian of a point x fixed to joint j has, for each revolute joint a on the
        way from the base to j, the column w_a x (x - o_a) (its world axis and origin),
        compiled over all k at once from the batched kinematics (`chain.point_jacobians`);
        pinocchio's joint Jacobians, read joint by joint from Python, took 84 against 11
        us for 12 spheres at 3 configurations."""
        index = np.atleast_1d(index)
        Qf = np.ascontiguousarray(self.full_configuration(Q))
        return chain.point_jacobians(
            Qf, np.ascontiguousarray(self.spheres.joint[index], dtype=np.int64),
            np.ascontiguousarray(self.spheres.center[index], dtype=float), self.dof,
            *self._chain,
        )  # fmt: skip

    @cached_property
    def sphere_links(self) -> tuple[tuple[str, ...], np.ndarray]:
        """The links that carry spheres, and each sphere's index into them."""
        links = tuple(dict.fromkeys(self.spheres.link))
        return links, np.array([links.index(n) for n in self.spheres.link], dtype=int)

    @cached_property
    def sphere_runs(self) -> tuple[np.ndarray, np.ndarray]:
        """Where each sphere link's spheres start in the sphere list, and how many it has
        (spheres are stored grouped by link)."""
        _, sphere_link = self.sphere_links
        if np.any(np.diff(sphere_link) < 0):
            raise ValueError("body spheres must be grouped by link")
        return np.searchsorted(sphere_link, np.arange(sphere_link.max() + 1)), np.bincount(
            sphere_link
        )

    @cached_property
    def hulls(self) -> tuple:
        """The convex hull of each collision mesh (None for a primitive), as shapes of their
        own: a mesh that carries its hull (coal's buildConvexRepresentation) answers its
        queries about a micrometre differently, and pinocchio shares loaded meshes between
        models, so hulls built on the meshes would make a plan depend on what the process
        planned before."""
        out = []
        for geometry in self.collision_model.geometryObjects:
            shape = geometry.geometry
            if not hasattr(shape, "vertices"):
                out.append(None)
                continue
            points = coal.StdVec_Vec3s()
            for v in np.asarray(shape.vertices()):
                points.append(v)
            out.append(coal.Convex.convexHull(points, False, ""))
        return tuple(out)

    @cached_property
    def motion_radii(self) -> np.ndarray:
        """(dof, G) bounds on each collision geometry's distance from each joint axis
        (`certificate.motion_radii`), the fingers held where this robot holds them."""
        from .certificate import motion_radii

        q = self.full_configuration(np.zeros(self.dof))
        return motion_radii(self.model, self.collision_model, q, self.dof)

    @cached_property
    def geometry_balls(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per collision geometry: its planned joint, and the centre (in that joint's frame)
        and radius of a ball holding it (`certificate.geometry_balls`), the fingers held
        where this robot holds them."""
        from .certificate import geometry_balls

        q = self.full_configuration(np.zeros(self.dof))
        return geometry_balls(self.model, self.collision_model, q, self.dof)

    @cached_property
    def link_motion_radii(self) -> np.ndarray:
        """(dof, links) bounds on each sphere link's sphere centres' distance from each
        joint axis over all configurations (`certificate.point_radii`; links as in
        `link_balls`), the fingers held where this robot holds them: a centre moves at most
        sum_j |dq_j| r[j, link] along a straight joint motion."""
        from .certificate import point_radii

        data = self.model.createData()
        pin.forwardKinematics(self.model, data, self.full_configuration(np.zeros(self.dof)))
        start, size = self.sphere_runs
        joint = self.link_balls[0]
        centres = self.spheres.center
        return np.stack(
            [
                point_radii(self.model, data, int(j), centres[a : a + n], self.dof)
                for j, a, n in zip(joint, start, size, strict=True)
            ],
            axis=1,
        )

    @cached_property
    def geometry_links(self) -> np.ndarray:
        """For each collision geometry, the index of its link among sphere_links."""
        links, _ = self.sphere_links
        out = []
        for geom in self.collision_model.geometryObjects:
            name = self.model.frames[geom.parentFrame].name
            if name not in links:
                raise ValueError(f"no body spheres cover collision geometry {geom.name}")
            out.append(links.index(name))
        return np.array(out, dtype=int)

    @cached_property
    def self_link_pairs(self) -> tuple[tuple[int, int], ...]:
        """Link pairs that may collide (SRDF), as indices into sphere_links."""
        g = self.geometry_links
        return tuple(sorted({(int(g[a]), int(g[b])) for a, b in self.self_pairs}))

    @cached_property
    def self_sphere_pairs(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Sphere pairs (ia, ib) between the links of each self_link_pairs entry, grouped
        per link pair; the third array holds where each group starts."""
        _, sphere_link = self.sphere_links
        ia, ib, start = [], [], []
        for a, b in self.self_link_pairs:
            sa, sb = np.flatnonzero(sphere_link == a), np.flatnonzero(sphere_link == b)
            start.append(len(ia))
            ia.extend(np.repeat(sa, sb.size))
            ib.extend(np.tile(sb, sa.size))
        return (
            np.array(ia, dtype=np.int64),
            np.array(ib, dtype=np.int64),
            np.array(start, dtype=np.int64),
        )

    def self_distances(
        self, C: np.ndarray, L: np.ndarray, cutoff: float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """For sphere centres C (S, M, 3) and link-ball centres L (S, links, 3), per
        sample and self_link_pairs entry: a lower bound on the links' distance (the balls',
        or below `cutoff` the closest sphere pair's gap), that pair's unit direction from
        its second sphere to its first, and its index into self_sphere_pairs (-1 where only
        the balls were measured); see `sdf.self_distances`."""
        C, L = (np.ascontiguousarray(x, dtype=float) for x in (C, L))
        r, radius = self.spheres.radius, self.link_balls[2]
        return sdf.self_distances(
            C, r, L, radius, *self._self_links, *self.self_sphere_pairs, cutoff
        )

    @cached_property
    def _self_links(self) -> tuple[np.ndarray, np.ndarray]:
        pairs = np.array(self.self_link_pairs, dtype=np.int64).reshape(-1, 2)
        return np.ascontiguousarray(pairs[:, 0]), np.ascontiguousarray(pairs[:, 1])

    def point_jacobian(
        self, q: np.ndarray, joint: int, point: np.ndarray, data: RobotData
    ) -> np.ndarray:
        """Positional Jacobian (3, dof) of a world point rigidly attached to `joint` at q."""
        pin.computeJointJacobians(self.model, data.data, self.full_configuration(q))
        J = pin.getJointJacobian(self.model, data.data, int(joint), pin.LOCAL_WORLD_ALIGNED)
        r = np.asarray(point) - data.data.oMi[int(joint)].translation
        return J[:3, : self.dof] - np.cross(r[:, None], J[3:, : self.dof], axis=0)

    def frame_pose(self, q: np.ndarray, frame: str) -> pin.SE3:
        """Where `frame` is (its world placement) at arm configuration q."""
        data = self.model.createData()
        pin.framesForwardKinematics(self.model, data, self.full_configuration(q))
        return data.oMf[self.model.getFrameId(frame)].copy()

    def retreat(
        self, q: np.ndarray, distance: float, frame: str = "panda_hand_tcp", iterations: int = 100
    ) -> np.ndarray | None:
        """A configuration with `frame` moved `distance` back along its own z axis (the
        approach direction of a grasp), orientation kept (`cartesian.reach`); None if that
        pose is not reached."""
        from .cartesian import reach

        if not self.model.existFrame(frame):
            return None
        target = self.frame_pose(q, frame) * pin.SE3(np.eye(3), np.array([0.0, 0.0, -distance]))
        return reach(self, q, target, frame, iterations)

    def inertia(self, q: np.ndarray, data: RobotData | None = None) -> np.ndarray:
        """Joint-space inertia matrix (7, 7) of the arm at q (fingers fixed); pinocchio's
        Python crba returns it whole (its C++ fills only the upper triangle)."""
        pin_data = data.data if data is not None else self.model.createData()
        M = pin.crba(self.model, pin_data, self.full_configuration(q))
        return M[: self.dof, : self.dof].copy()

    def check_configuration(self, q: np.ndarray, what: str) -> np.ndarray:
        """Validate an arm configuration: seven finite values within the joint limits."""
        try:
            q = np.asarray(q, dtype=float)
        except (TypeError, ValueError) as exc:
            raise PlanningInputError(f"{what} is not a vector of {self.dof} numbers") from exc
        if q.shape != (self.dof,):
            raise PlanningInputError(f"{what} has {q.size} values, expected {self.dof}")
        if not np.all(np.isfinite(q)):
            raise PlanningInputError(f"{what} contains NaN or infinite values")
        bad = np.flatnonzero((q < self.lower - 1e-9) | (q > self.upper + 1e-9))
        if bad.size:
            j = bad[0]
            raise PlanningInputError(
                f"{what} is out of joint limits: {self.joint_names[j]} = {q[j]:.4f} "
                f"not in [{self.lower[j]:.4f}, {self.upper[j]:.4f}]"
            )
        return q


def _self_collision_pairs(collision_model: pin.GeometryModel, srdf_path: str, model: pin.Model):
    gm = collision_model.copy()
    gm.addAllCollisionPairs()
    pin.removeCollisionPairs(model, gm, srdf_path)
    pairs = []
    for cp in gm.collisionPairs:
        a, b = gm.geometryObjects[cp.first], gm.geometryObjects[cp.second]
        if a.parentJoint != b.parentJoint:
            pairs.append((int(cp.first), int(cp.second)))
    return tuple(pairs)


@lru_cache(maxsize=8)
def load_panda(finger: float = DEFAULT_FINGER, spheres_path: Path = DEFAULT_SPHERES) -> Robot:
    """Load the example-robot-data Panda with its collision meshes, SRDF pairs and body spheres.

    Cached: a Robot is immutable, and loading the meshes takes about half a second."""
    if not np.isfinite(finger) or not 0.0 <= finger <= 0.1:
        raise PlanningInputError(f"finger opening {finger} m is outside [0, 0.1]")
    loader = example_robot_data.robots_loader.ROBOTS["panda"]()
    wrapper = loader.robot
    model = wrapper.model
    return Robot(
        model=model,
        collision_model=wrapper.collision_model,
        visual_model=wrapper.visual_model,
        spheres=load_spheres(model, spheres_path),
        joint_names=ARM_JOINTS,
        fixed_values=(float(finger), float(finger)),
        name="panda",
        self_pairs=_self_collision_pairs(wrapper.collision_model, loader.srdf_path, model),
        acceleration_limit=PANDA_ACCELERATION_LIMIT,
        jerk_limit=PANDA_JERK_LIMIT,
    )
