"""Planar worlds of the paper's 2-D experiments: a 3-DoF planar arm, a point robot, and
scenes of tall cylinders and boxes standing on the plane z = 0.

Both robots are ordinary `Robot`s (a pinocchio model built in code, coal collision
geometry, body spheres), so the planner, the workspace cost and the dense validation run
on them unchanged. Obstacles are centred at z = 0 and tall in z, so in the plane of the
robot they are circles and rectangles. Units are metres; the arm reaches 1 m.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache

import coal
import numpy as np
import pinocchio as pin

from .robot import BodySpheres, Robot
from .scene import Scene, SceneObject

ARM_LENGTHS = (0.4, 0.35, 0.25)
ARM_RADIUS = 0.03
SPHERE_PADDING = 0.01  # sphere radius = capsule radius + this
ARM_LIMITS = (np.pi, 2.8, 2.8)  # |q_j| bound: the outer links may not fold back onto their parent
# Elbow bent the same way at both ends: the straight line in joint space stays away from
# the stretched-out (singular) arm, where no first-order step can pull the tip inwards.
ARM_START = np.array([-1.5, 1.3, 0.9])
ARM_GOAL = np.array([1.5, 0.9, 1.3])

POINT_RADIUS = 0.03
MAZE_START = np.array([0.06, 0.5])
MAZE_GOAL = np.array([0.94, 0.5])

# rad or m: the check step of these robots (`Robot.check_step`), the first version's 0.01.
# The maze's step sweep is sensitive to it: at the Panda's 0.02 the Gaussian at lambda = 4
# cleared the maze after 89 iterations instead of 48 (fewer colliding states steer its
# corrections), and these numbers reproduce the paper's, not a speed target.
CHECK_STEP = 0.01
OBSTACLE_HEIGHT = 1.0  # tall in z: the planar robot at z = 0 meets the obstacle's circle
START_GOAL_CLEARANCE = 0.05  # random obstacles stay this far from the arm at start and goal


def _link_inertia(length: float, mass_per_length: float = 1.0) -> pin.Inertia:
    """A thin rod along the link's x axis from 0 to `length`."""
    m = mass_per_length * length
    rod = m * length**2 / 12.0
    return pin.Inertia(m, np.array([0.5 * length, 0.0, 0.0]), np.diag([1e-4 * m, rod, rod]))


def _capsule_spheres(length: float, radius: float, padding: float) -> tuple[np.ndarray, float]:
    """Centres along x in [0, length] and the radius of spheres that cover a capsule.

    A capsule point lies at most `radius` from its axis; with spheres of radius
    R = radius + padding every s apart on the axis, the worst point (on the surface, half
    way between two centres) is sqrt((s/2)^2 + radius^2) from a centre, so s <= 2 sqrt(R^2
    - radius^2) covers the cylinder part, and the end spheres cover the caps.
    """
    R = radius + padding
    spacing = 2.0 * np.sqrt(R * R - radius * radius)
    n = int(np.ceil(length / spacing)) + 1
    centres = np.zeros((n, 3))
    centres[:, 0] = np.linspace(0.0, length, n)
    return centres, R


def _placement_along_x(length: float) -> pin.SE3:
    """Placement of a coal capsule (axis = local z) so it runs along x from 0 to length."""
    R = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])  # z -> x
    return pin.SE3(R, np.array([0.5 * length, 0.0, 0.0]))


def _add_link(
    model: pin.Model,
    parent: int,
    previous_frame: int,
    joint: pin.JointModel,
    placement: pin.SE3,
    joint_name: str,
    link: str,
    limits: tuple[float, float],
    inertia: pin.Inertia,
    velocity: float = 2.0,
) -> tuple[int, int]:
    """Add a one-DoF joint with its bounds, a body of `inertia` on it, its joint frame and
    a body frame named `link` on the joint; returns (joint id, body frame id)."""
    effort, speed = np.array([10.0]), np.array([velocity])
    lo, hi = np.array([limits[0]]), np.array([limits[1]])
    jid = model.addJoint(parent, joint, placement, joint_name, effort, speed, lo, hi)
    model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
    jframe = model.addJointFrame(jid, previous_frame)
    return jid, model.addBodyFrame(link, jid, pin.SE3.Identity(), jframe)


def planar_arm(
    lengths: Sequence[float] = ARM_LENGTHS,
    radius: float = ARM_RADIUS,
    padding: float = SPHERE_PADDING,
) -> Robot:
    """A planar arm of revolute joints about z with links along x, base at the origin.

    Each link `link{i}` carries a capsule of `radius` (collision and visual geometry) and
    spheres covering it; non-adjacent link pairs may self-collide. A frame `tip` marks the
    end of the last link.
    """
    lengths = tuple(float(x) for x in lengths)
    model = pin.Model()
    model.name = "planar_arm"
    collision = pin.GeometryModel()
    joint_ids, centres, radii, links = [], [], [], []
    parent, previous_frame, offset = 0, 0, 0.0
    n = len(lengths)
    limits = ARM_LIMITS if n == len(ARM_LIMITS) else (np.pi,) * n
    for i, length in enumerate(lengths, start=1):
        bound = float(limits[i - 1])
        link = f"link{i}"
        placement = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
        jid, fid = _add_link(
            model,
            parent,
            previous_frame,
            pin.JointModelRZ(),
            placement,
            f"joint{i}",
            link,
            limits=(-bound, bound),
            inertia=_link_inertia(length),
        )
        collision.addGeometryObject(
            pin.GeometryObject(
                link, jid, fid, _placement_along_x(length), coal.Capsule(radius, length)
            )
        )
        c, r = _capsule_spheres(length, radius, padding)
        joint_ids += [jid] * len(c)
        centres.append(c)
        radii += [r] * len(c)
        links += [link] * len(c)
        parent, previous_frame, offset = jid, fid, length
    tip_placement = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
    model.addFrame(pin.Frame("tip", parent, previous_frame, tip_placement, pin.OP_FRAME))
    for g in collision.geometryObjects:
        g.meshColor = np.array([0.3, 0.45, 0.8, 1.0])
    spheres = BodySpheres(
        np.array(joint_ids, dtype=int),
        np.concatenate(centres),
        np.array(radii),
        tuple(links),
        0.0,
    )
    self_pairs = tuple((a, b) for a in range(n) for b in range(a + 2, n))
    return Robot(
        model=model,
        collision_model=collision,
        visual_model=collision.copy(),
        spheres=spheres,
        joint_names=tuple(f"joint{i}" for i in range(1, n + 1)),
        self_pairs=self_pairs,
        name="planar_arm",
        check_step=CHECK_STEP,
    )


def point_robot(
    radius: float = POINT_RADIUS, lower=(-0.2, -0.2), upper=(1.2, 1.2), padding: float = 0.0
) -> Robot:
    """A disc in the plane on two prismatic joints (x, y): the maze robot.

    One body sphere (of radius + padding) and a coal sphere of `radius` on link `point`.
    """
    model = pin.Model()
    model.name = "point_robot"
    mass = pin.Inertia(0.5, np.zeros(3), 1e-3 * np.eye(3))
    limits = list(zip(lower, upper, strict=True))
    here = pin.SE3.Identity()
    jx, fx = _add_link(model, 0, 0, pin.JointModelPX(), here, "x", "carriage", limits[0], mass)
    jy, fid = _add_link(model, jx, fx, pin.JointModelPY(), here, "y", "point", limits[1], mass)
    collision = pin.GeometryModel()
    obj = pin.GeometryObject("point", jy, fid, pin.SE3.Identity(), coal.Sphere(radius))
    obj.meshColor = np.array([0.8, 0.3, 0.2, 1.0])
    collision.addGeometryObject(obj)
    spheres = BodySpheres(
        np.array([jy]), np.zeros((1, 3)), np.array([radius + padding]), ("point",), 0.0
    )
    return Robot(
        model=model,
        collision_model=collision,
        visual_model=collision.copy(),
        spheres=spheres,
        joint_names=("x", "y"),
        name="point_robot",
        check_step=CHECK_STEP,
    )


def cylinder(name: str, x: float, y: float, radius: float, height: float = OBSTACLE_HEIGHT):
    """A tall upright cylinder centred at (x, y, 0): a circle in the plane."""
    return SceneObject(
        name,
        "cylinder",
        (float(height), float(radius)),
        np.eye(3),
        np.array([x, y, 0.0], dtype=float),
        coal.Cylinder(float(radius), float(height)),
    )


def box(name: str, lo: Sequence[float], hi: Sequence[float], height: float = OBSTACLE_HEIGHT):
    """A tall axis-aligned box over the rectangle [lo, hi] of the plane, centred at z = 0."""
    lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    size = (float(hi[0] - lo[0]), float(hi[1] - lo[1]), float(height))
    centre = np.array([0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.0])
    return SceneObject(name, "box", size, np.eye(3), centre, coal.Box(*size))


@lru_cache(maxsize=1)
def _default_arm() -> Robot:
    return planar_arm()


def link_segments(robot: Robot, Q: np.ndarray) -> np.ndarray:
    """Start and end points (S, L, 2, 2) in the plane of every capsule link of a planar
    robot along configurations Q (S, D): the link's joint origin and its far end."""
    placements = robot.joint_placements(np.atleast_2d(Q))
    out = []
    for geom in robot.collision_model.geometryObjects:
        if not isinstance(geom.geometry, coal.Capsule):
            continue
        j = geom.parentJoint
        length = 2.0 * geom.geometry.halfLength
        ends = Robot.points(placements, np.array([j, j]), np.array([[0, 0, 0], [length, 0, 0]]))
        out.append(ends[..., :2])
    return np.stack(out, axis=1)


def _segment_distances(centres: np.ndarray, segments: np.ndarray) -> np.ndarray:
    """Distances (S, L, K) from K points (K, 2) to segments (S, L, 2, 2) in the plane."""
    a, b = segments[..., 0, :][..., None, :], segments[..., 1, :][..., None, :]
    ab = b - a
    u = np.clip(np.sum((centres - a) * ab, -1) / np.sum(ab * ab, -1), 0.0, 1.0)
    return np.linalg.norm(centres - (a + u[..., None] * ab), axis=-1)


def random_scene(
    seed: int,
    n_obstacles: int = 12,
    radius_range: tuple[float, float] = (0.04, 0.1),
    reach: float = 1.05,
    start: np.ndarray = ARM_START,
    goal: np.ndarray = ARM_GOAL,
    clearance: float = START_GOAL_CLEARANCE,
) -> Scene:
    """Random circles in the planar arm's workspace that leave start and goal free.

    Centres are uniform over the disc of radius `reach` around the base, radii uniform in
    `radius_range`. A circle closer than `clearance` to the arm at start or goal is rejected
    and drawn again, and so is one within `clearance` of the disc that the first link
    sweeps (it would block every motion about the base). Deterministic from the seed
    (numpy's default_rng).
    """
    robot = _default_arm()
    rng = np.random.default_rng(seed)
    segments = link_segments(robot, np.stack([start, goal]))  # (2, L, 2, 2)
    capsule = ARM_RADIUS
    first_link = float(robot.model.jointPlacements[2].translation[0]) + capsule
    objects = []
    while len(objects) < n_obstacles:
        rho = reach * np.sqrt(rng.uniform())
        phi = rng.uniform(-np.pi, np.pi)
        r = rng.uniform(*radius_range)
        c = np.array([rho * np.cos(phi), rho * np.sin(phi)])
        gap = _segment_distances(c[None], segments).min() - capsule - r
        if gap < clearance or rho - r < first_link + clearance:
            continue
        objects.append(cylinder(f"circle{len(objects)}", c[0], c[1], r))
    return Scene(tuple(objects), f"random{seed}")


def maze_scene() -> Scene:
    """The point robot's maze in the unit square: outer walls and two offset blocks, one
    hanging from the top and one standing on the bottom, so the straight line from
    MAZE_START to MAZE_GOAL is blocked twice and the path must bend into an S."""
    w = 0.3
    objects = (
        box("wall_bottom", (-w, -w), (1 + w, 0.0)),
        box("wall_top", (-w, 1.0), (1 + w, 1 + w)),
        box("wall_left", (-w, 0.0), (0.0, 1.0)),
        box("wall_right", (1.0, 0.0), (1 + w, 1.0)),
        box("block_top", (0.1, 0.38), (0.38, 1.0)),
        box("block_bottom", (0.62, 0.0), (0.9, 0.62)),
    )
    return Scene(objects, "maze")


def _draw_object(ax, obj: SceneObject, colour: str) -> None:
    from matplotlib.patches import Circle, Polygon

    if obj.kind in ("cylinder", "sphere"):
        r = obj.dimensions[1] if obj.kind == "cylinder" else obj.dimensions[0]
        ax.add_patch(Circle(obj.translation[:2], r, color=colour, lw=0))
        return
    hx, hy, _ = obj.half_extents
    corners = np.array([[-hx, -hy, 0], [hx, -hy, 0], [hx, hy, 0], [-hx, hy, 0]])
    world = corners @ obj.rotation.T + obj.translation
    ax.add_patch(Polygon(world[:, :2], closed=True, color=colour, lw=0))


def draw(
    ax,
    scene: Scene,
    robot: Robot,
    trajectories: Sequence[tuple[str, str, np.ndarray]] = (),
    poses: int = 6,
    obstacle_colour: str = "0.6",
    limits: tuple[float, float, float, float] | None = None,
) -> None:
    """Draw a planar scene and trajectories on a matplotlib Axes.

    `trajectories` holds (label, colour, Q) with Q (T, D) uniform samples of a motion.
    For an arm, the tip path is drawn with `poses` arm poses along it (start and goal
    included); for the point robot, the path of its centre and its disc at those poses.
    """
    from matplotlib.patches import Circle

    for obj in scene.objects:
        _draw_object(ax, obj, obstacle_colour)
    is_arm = any(
        isinstance(g.geometry, coal.Capsule) for g in robot.collision_model.geometryObjects
    )
    for label, colour, Q in trajectories:
        Q = np.atleast_2d(np.asarray(Q, dtype=float))
        pick = np.unique(np.linspace(0, len(Q) - 1, max(poses, 2)).round().astype(int))
        if is_arm:
            seg = link_segments(robot, Q)  # (T, L, 2, 2)
            tip = seg[:, -1, 1]
            ax.plot(tip[:, 0], tip[:, 1], color=colour, lw=1.5, label=label)
            for k in pick:
                chain = np.concatenate([seg[k, :, 0], seg[k, -1:, 1]])
                ax.plot(chain[:, 0], chain[:, 1], "-o", color=colour, lw=2, ms=2.5, alpha=0.45)
        else:
            centre = robot.sphere_centers(Q)[:, 0, :2]
            r = float(robot.collision_model.geometryObjects[0].geometry.radius)
            ax.plot(centre[:, 0], centre[:, 1], color=colour, lw=1.5, label=label)
            for k in pick:
                ax.add_patch(Circle(centre[k], r, fill=False, color=colour, lw=1, alpha=0.6))
    if limits is None:
        limits = (-1.15, 1.15, -1.15, 1.15) if is_arm else (-0.05, 1.05, -0.05, 1.05)
    ax.set_xlim(limits[0], limits[1])
    ax.set_ylim(limits[2], limits[3])
    ax.set_aspect("equal")
    if trajectories:
        ax.legend(loc="lower left", fontsize="small")
