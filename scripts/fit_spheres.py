"""Fit body spheres to the Panda's collision geometry and write robots/panda_spheres.yaml.

Deterministic (fixed seeds; numpy/scipy only for the fitting). For every link:

1. Collect its collision geometry (STL meshes as coal BVH models, finger boxes) as parts,
   with vertices in the link's own frame (the pinocchio frame named like the link): a
   geometry's placement is relative to its parent joint, so it is mapped through the inverse
   of the link frame's placement. Every part is a closed, (nearly) convex solid.
2. Sample the surface densely: every vertex, every vertex of a longest-edge bisection of the
   triangles down to edges of at most SPACING, and area-weighted random points. With edges
   of at most SPACING, every surface point lies within SPACING / sqrt(3) of a sample, less
   than PADDING; so a sphere that holds its samples PADDING inside its surface also covers
   the surface between them.
3. The bulge of a sphere (how far its surface gets from the solid) is at most
   r - depth(centre), and exactly that for a convex solid. Each sample goes to the sphere
   that covers it with the least bulge; each sphere is shrunk onto its cluster
   (Badoiu-Clarkson minimum enclosing ball, then a Nelder-Mead search of the centre for the
   least max-distance - depth, a convex function for a convex part); repeated while the
   worst bulge drops (a minimax Lloyd iteration).
4. K grows one at a time, from the better of splitting the worst sphere in two (2-means of
   its cluster) and seeded k-means++ restarts, until the worst bulge is within the link's
   target; then spheres are dropped one at a time while the others, refitted, stay within
   it. The fit runs on one sample per FIT_VOXEL voxel, then is polished on all samples.

Centres are rounded to 4 decimals and radii recomputed from the rounded centres and rounded
up, so every sample stays at least PADDING inside a sphere of its own link. The padding is in
the radii, and with it the spheres cover the whole surface (step 2); the planner's checks
subtract it once more from sphere distances, as a safety margin.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.cluster.vq import kmeans2
from scipy.optimize import minimize
from scipy.spatial import ConvexHull

from rkhs_planner.body_spheres import PANDA_SPHERE_LINKS

SEED = 20240531
SPACING = 0.002  # m: longest triangle edge after refinement, and random sample spacing
PADDING = 0.0015  # m: every sample lies at least this far inside some sphere (in the radii)
FIT_VOXEL = 0.003  # m: the spheres are fitted on one sample per voxel, then polished on all
RESTARTS = 2  # k-means restarts tried for each K besides splitting the worst sphere
MAX_SPHERES = 40  # per link
DECIMALS = 4

LINKS = PANDA_SPHERE_LINKS
# Largest bulge (m) accepted per link; the fewest spheres that stay within it are kept.
# The meshes have flat joint faces with sharp 90-degree rims: one sphere covering a whole rim
# of radius R from the axis bulges at least R (sqrt(2) - 1) (23 mm for R = 55 mm), so going
# below about 2 cm needs rings of spheres and the count grows fast (see --curves).
ARM_TARGET = 0.020  # panda_link1 .. panda_link7 (--arm-target)
TARGET_RATIO = {
    "panda_link0": 1.25,  # the fixed base: its spheres never move
    "panda_hand": 1.0,
    "panda_leftfinger": 0.8,
    "panda_rightfinger": 0.8,
}

OUTPUT = Path(__file__).resolve().parent.parent / "robots" / "panda_spheres.yaml"

# Corner k of a box has signs (-1)^(1 + bit): bit 2 for x, bit 1 for y, bit 0 for z.
BOX_TRIANGLES = np.array(
    [
        [0, 1, 2], [1, 3, 2], [4, 6, 5], [5, 6, 7],  # -x, +x
        [0, 4, 1], [1, 4, 5], [2, 3, 6], [3, 7, 6],  # -y, +y
        [0, 2, 4], [2, 6, 4], [1, 5, 3], [3, 5, 7],  # -z, +z
    ]
)  # fmt: skip


@dataclass
class Part:
    """One convex piece of a link's collision geometry, in the link frame."""

    name: str
    vertices: np.ndarray  # (n, 3)
    triangles: np.ndarray  # (m, 3) indices, outward orientation
    normals: np.ndarray  # (f, 3) outward unit normals of the hull facets
    offsets: np.ndarray  # (f,) inside is normals @ x + offsets <= 0

    def depth(self, x: np.ndarray) -> np.ndarray:
        """Depth of x (..., 3) in this part's convex hull (distance to the hull's surface if
        inside, negative outside): fast, used while fitting."""
        return -(x @ self.normals.T + self.offsets).max(axis=-1)

    def exact_depth(self, x: np.ndarray) -> np.ndarray:
        """Distance from points x (n, 3) inside the hull to the mesh triangles (the hull depth
        outside it): the depth in the mesh itself, which may fold slightly inside its hull."""
        hull = self.depth(x)
        tri = point_triangle_distance(x, self.vertices[self.triangles]).min(axis=1)
        return np.where(hull > 0, np.minimum(tri, hull), hull)


def box_mesh(half: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    return signs * half, BOX_TRIANGLES.copy()


def geometry_mesh(geometry) -> tuple[np.ndarray, np.ndarray]:
    import coal

    if isinstance(geometry, coal.BVHModelBase):
        vertices = np.asarray(geometry.vertices(), dtype=float).copy()
        tris = [geometry.tri_indices(i) for i in range(geometry.num_tris)]
        return vertices, np.array([[t[0], t[1], t[2]] for t in tris], dtype=int)
    if isinstance(geometry, coal.Box):
        return box_mesh(np.asarray(geometry.halfSide, dtype=float))
    raise TypeError(f"unsupported collision geometry {type(geometry).__name__}")


def make_part(name: str, vertices: np.ndarray, triangles: np.ndarray) -> Part:
    a, b, c = (vertices[triangles[:, k]] for k in range(3))
    volume = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0
    hull = ConvexHull(vertices)
    on_hull = len(np.unique(hull.vertices)) == len(np.unique(np.round(vertices, 9), axis=0))
    if volume <= 0 or not on_hull or hull.volume - volume > 1e-3 * hull.volume:
        raise ValueError(
            f"{name}: mesh is not a closed, outward-oriented, (nearly) convex solid "
            f"(volume {volume:.3e}, hull {hull.volume:.3e}); the fitting assumes one"
        )
    return Part(name, vertices, triangles, hull.equations[:, :3], hull.equations[:, 3])


def load_link_parts(model, collision_model) -> dict[str, list[Part]]:
    """Collision geometry per link as convex parts with vertices in the link frame."""
    parts: dict[str, list[Part]] = {link: [] for link in LINKS}
    for obj in collision_model.geometryObjects:
        link = model.frames[obj.parentFrame].name
        if link not in parts:
            raise ValueError(f"geometry {obj.name} hangs on unexpected frame {link}")
        frame = model.frames[model.getFrameId(link)]
        if frame.parentJoint != obj.parentJoint:
            raise ValueError(f"geometry {obj.name} and frame {link} have different joints")
        link_from_geom = frame.placement.inverse() * obj.placement
        vertices, triangles = geometry_mesh(obj.geometry)
        vertices = vertices @ link_from_geom.rotation.T + link_from_geom.translation
        parts[link].append(make_part(obj.name, vertices, triangles))
    for link, found in parts.items():
        if not found:
            raise ValueError(f"no collision geometry for {link}")
    return parts


def refine(corners: np.ndarray, spacing: float) -> np.ndarray:
    """Longest-edge bisection of triangles (m, 3, 3) until no edge is longer than spacing."""
    done = []
    tri = corners
    while len(tri):
        edges = np.stack([tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 1], tri[:, 0] - tri[:, 2]], 1)
        length = np.linalg.norm(edges, axis=2)
        small = length.max(axis=1) <= spacing
        done.append(tri[small])
        tri, length = tri[~small], length[~small]
        k = length.argmax(axis=1)  # edge k joins vertex k and k + 1
        order = (k[:, None] + np.arange(3)) % 3
        t = np.take_along_axis(tri, order[:, :, None], axis=1)
        mid = 0.5 * (t[:, 0] + t[:, 1])
        tri = np.concatenate(
            [np.stack([t[:, 0], mid, t[:, 2]], 1), np.stack([mid, t[:, 1], t[:, 2]], 1)]
        )
    return np.concatenate(done)


def surface_samples(parts: list[Part], rng: np.random.Generator) -> np.ndarray:
    """All vertices, refined-triangle vertices and area-weighted random surface points."""
    out = []
    for part in parts:
        corners = part.vertices[part.triangles]
        fine = refine(corners, SPACING)
        out.append(part.vertices)
        out.append(fine.reshape(-1, 3))
        area = 0.5 * np.linalg.norm(
            np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1
        )
        count = math.ceil(area.sum() / SPACING**2)
        pick = rng.choice(len(corners), size=count, p=area / area.sum())
        u, v = rng.random(count), rng.random(count)
        flip = u + v > 1
        u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
        c = corners[pick]
        out.append(c[:, 0] + u[:, None] * (c[:, 1] - c[:, 0]) + v[:, None] * (c[:, 2] - c[:, 0]))
    return np.unique(np.round(np.concatenate(out), 9), axis=0)


def depth(parts: list[Part], x: np.ndarray) -> np.ndarray:
    """Depth of x inside the union of the parts' hulls (a lower bound for a union)."""
    return np.max([p.depth(x) for p in parts], axis=0)


def exact_depth(parts: list[Part], x: np.ndarray) -> np.ndarray:
    """Depth of x (n, 3) inside the union of the meshes (a lower bound for a union)."""
    return np.max([p.exact_depth(x) for p in parts], axis=0)


def voxel_subset(points: np.ndarray, size: float) -> np.ndarray:
    keys = np.floor(points / size).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return points[np.sort(first)]


def bc_ball(points: np.ndarray, centre: np.ndarray, iters: int = 200) -> np.ndarray:
    """Badoiu-Clarkson iterations towards the minimum enclosing ball; returns the centre."""
    c = centre.copy()
    for i in range(1, iters + 1):
        far = points[np.argmax(((points - c) ** 2).sum(1))]
        c += (far - c) / (i + 1)
    return c


def bulge_of(parts: list[Part], points: np.ndarray, c: np.ndarray) -> float:
    r = np.sqrt(((points - c) ** 2).sum(1).max()) + PADDING
    return float(r - depth(parts, c[None])[0])


def shrink(parts: list[Part], cluster: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Centre for a sphere around cluster with the smallest bulge found (never worse)."""
    if len(cluster) > 8:
        try:
            cluster = cluster[ConvexHull(cluster).vertices]  # max distance is attained there
        except Exception:  # noqa: BLE001  (degenerate cluster: keep all points)
            pass
    best = centre.copy()
    best_b = bulge_of(parts, cluster, best)
    meb = bc_ball(cluster, centre)
    start = meb if bulge_of(parts, cluster, meb) < best_b else best
    res = minimize(
        lambda c: bulge_of(parts, cluster, c),
        start,
        method="Nelder-Mead",
        options={
            "xatol": 1e-6,
            "fatol": 1e-7,
            "maxiter": 2000,
            "initial_simplex": start + np.vstack([np.zeros(3), 0.003 * np.eye(3)]),
        },
    )
    for c in (meb, res.x):
        b = bulge_of(parts, cluster, c)
        if b < best_b:
            best, best_b = np.asarray(c, dtype=float).copy(), b
    return best


def fibonacci_sphere(n: int) -> np.ndarray:
    i = np.arange(n) + 0.5
    phi = np.arccos(1 - 2 * i / n)
    theta = np.pi * (1 + 5**0.5) * i
    return np.column_stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)])


def point_triangle_distance(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Distances (n, m) from points (n, 3) to triangles (m, 3, 3) (Ericson, region tests)."""
    a, b, c = tri[None, :, 0], tri[None, :, 1], tri[None, :, 2]
    p = p[:, None, :]
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = (ab * ap).sum(-1), (ac * ap).sum(-1)
    bp = p - b
    d3, d4 = (ab * bp).sum(-1), (ac * bp).sum(-1)
    cp = p - c
    d5, d6 = (ab * cp).sum(-1), (ac * cp).sum(-1)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = va + vb + vc
        v = vb / denom
        w = vc / denom
        q = a + ab * v[..., None] + ac * w[..., None]  # interior
        t_ab = d1 / (d1 - d3)
        t_ac = d2 / (d2 - d6)
        t_bc = (d4 - d3) / ((d4 - d3) + (d5 - d6))
    q = np.where(((vc <= 0) & (d1 >= 0) & (d3 <= 0))[..., None], a + ab * t_ab[..., None], q)
    q = np.where(((vb <= 0) & (d2 >= 0) & (d6 <= 0))[..., None], a + ac * t_ac[..., None], q)
    q = np.where(
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0))[..., None], b + (c - b) * t_bc[..., None], q
    )
    q = np.where(((d1 <= 0) & (d2 <= 0))[..., None], a, q)
    q = np.where(((d3 >= 0) & (d4 <= d3))[..., None], b, q)
    q = np.where(((d6 >= 0) & (d5 <= d6))[..., None], c, q)
    return np.sqrt(((p - q) ** 2).sum(-1))


def sampled_bulge(parts: list[Part], spheres: np.ndarray, n: int = 400) -> np.ndarray:
    """Per sphere: largest distance from a point of its surface to the solid (sampled)."""
    dirs = fibonacci_sphere(n)
    out = np.empty(len(spheres))
    for k, (x, y, z, r) in enumerate(spheres):
        pts = np.array([x, y, z]) + r * dirs
        dist = np.full(n, np.inf)
        for part in parts:
            inside = part.depth(pts) >= 0
            d = np.zeros(n)
            if (~inside).any():
                d[~inside] = point_triangle_distance(
                    pts[~inside], part.vertices[part.triangles]
                ).min(1)
            dist = np.minimum(dist, d)
        out[k] = dist.max()
    return out


def assign(parts: list[Part], points: np.ndarray, centres: np.ndarray):
    """Each point goes to the sphere that covers it with the least bulge.

    Returns the owner of each point and each sphere's bulge (r - depth(c), r = farthest owned
    point + padding); -inf for a sphere that owns nothing."""
    dist = np.sqrt(((points[:, None, :] - centres[None]) ** 2).sum(-1))
    cost = dist - depth(parts, centres)[None]
    owner = cost.argmin(axis=1)
    need = cost[np.arange(len(points)), owner] + PADDING
    bulge = np.full(len(centres), -np.inf)
    np.maximum.at(bulge, owner, need)
    return owner, bulge


def lloyd(parts: list[Part], points: np.ndarray, centres: np.ndarray, rounds: int = 10):
    """Minimax Lloyd: assign, then shrink each sphere onto its cluster, while the worst bulge
    drops. Returns (worst bulge, centres, per-sphere bulge)."""
    best = None
    for _ in range(rounds):
        owner, bulge = assign(parts, points, centres)
        used = np.isfinite(bulge)
        if best is not None and bulge.max() >= best[0] - 1e-6:
            break
        best = (float(bulge.max()), centres[used].copy(), bulge[used].copy())
        owner = np.searchsorted(np.flatnonzero(used), owner)
        centres = np.array(
            [shrink(parts, points[owner == k], c) for k, c in enumerate(centres[used])]
        )
    return best


def split_worst(parts: list[Part], points: np.ndarray, centres: np.ndarray, bulge, seed: int):
    """Replace the sphere with the largest bulge by two (2-means of its cluster)."""
    k = int(np.argmax(bulge))
    owner, _ = assign(parts, points, centres)
    cluster = points[owner == k]
    _, label = kmeans2(cluster, 2, minit="++", seed=np.random.default_rng(seed))
    halves = [cluster[label == j].mean(0) for j in range(2) if (label == j).any()]
    return np.concatenate([np.delete(centres, k, axis=0), halves])


def kmeans_start(points: np.ndarray, k: int, seed: int) -> np.ndarray:
    _, label = kmeans2(points, k, minit="++", seed=np.random.default_rng(seed))
    return np.array([points[label == j].mean(0) for j in range(k) if (label == j).any()])


def polish(parts: list[Part], dense: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Fit the spheres to all dense samples, then round: centres to DECIMALS, radii
    recomputed from the rounded centres and rounded up. Returns (K, 4) [x, y, z, r]."""
    for _ in range(2):
        owner, bulge = assign(parts, dense, centres)
        used = np.isfinite(bulge)
        owner = np.searchsorted(np.flatnonzero(used), owner)
        centres = np.array(
            [shrink(parts, dense[owner == k], c) for k, c in enumerate(centres[used])]
        )
    owner, bulge = assign(parts, dense, centres)
    used = np.flatnonzero(np.isfinite(bulge))
    owner = np.searchsorted(used, owner)
    c = np.round(centres[used], DECIMALS)
    scale = 10.0**DECIMALS
    radii = []
    for k in range(len(c)):
        far = np.sqrt(((dense[owner == k] - c[k]) ** 2).sum(1)).max()
        radii.append(math.ceil((far + PADDING) * scale + 1e-6) / scale)
    return np.column_stack([c, radii])


@dataclass
class Fit:
    link: str
    spheres: np.ndarray  # (K, 4) rounded, link frame
    bulge: np.ndarray  # (K,) r - depth(centre) in the mesh: an upper bound of each bulge
    target: float
    curve: list[tuple[int, float]]  # (K, worst bulge on the fitting samples) tried


def finish(link, parts, dense, centres, target, curve) -> Fit:
    spheres = polish(parts, dense, centres)
    bulge = spheres[:, 3] - exact_depth(parts, spheres[:, :3])
    return Fit(link, spheres, bulge, target, curve)


def prune(parts, points, dense, fit: Fit) -> Fit:
    """Drop spheres one at a time (least loaded first) while the others, refitted, stay
    within the target."""
    centres = fit.spheres[:, :3]
    while len(centres) > 1:
        _, centres, bulge = lloyd(parts, points, centres)
        for k in np.argsort(bulge, kind="stable"):
            worst, fewer, _ = lloyd(parts, points, np.delete(centres, k, axis=0))
            if worst > fit.target:
                continue
            trial = finish(fit.link, parts, dense, fewer, fit.target, fit.curve)
            if trial.bulge.max() <= fit.target:
                fit, centres = trial, fewer
                break
        else:
            break
    return fit


def fit_link(link: str, parts: list[Part], target: float, seed: int):
    """The fewest spheres found whose bulge stays within target: grow K one at a time until
    the target is met, then prune."""
    rng = np.random.default_rng(seed)
    dense = surface_samples(parts, rng)
    points = voxel_subset(dense, FIT_VOXEL)
    best = lloyd(parts, points, points.mean(0, keepdims=True))
    curve = [(len(best[1]), best[0])]
    fit = None
    for k in range(2, MAX_SPHERES + 1):
        tries = [lloyd(parts, points, split_worst(parts, points, best[1], best[2], seed + k))]
        for r in range(RESTARTS):
            tries.append(lloyd(parts, points, kmeans_start(points, k, seed + 1000 * r + k)))
        best = min(tries, key=lambda t: (t[0], len(t[1])))
        curve.append((len(best[1]), best[0]))
        if best[0] <= target:
            fit = finish(link, parts, dense, best[1], target, curve)
            if fit.bulge.max() <= target:
                return prune(parts, points, dense, fit), dense
    print(f"warning: {link} needs more than {MAX_SPHERES} spheres for {target * 1e3:.1f} mm")
    return fit or finish(link, parts, dense, best[1], target, curve), dense


def coverage_margin(points: np.ndarray, spheres: np.ndarray) -> np.ndarray:
    """Per point: how far inside the sphere it is deepest in (r - |p - c|)."""
    d = np.sqrt(((points[:, None, :] - spheres[None, :, :3]) ** 2).sum(-1))
    return (spheres[None, :, 3] - d).max(1)


def write_yaml(path: Path, fits: list[Fit]) -> None:
    lines = [
        "# Body spheres of the Franka Panda, covering its collision geometry (example-robot-data).",
        "# GENERATED by scripts/fit_spheres.py -- do not edit by hand; rerun the script instead.",
        "# Centres are in each link's own frame (the pinocchio frame named like the link), metres.",
        "# Every surface sample (all mesh vertices and box corners, refined-triangle vertices",
        f"# at most {SPACING * 1000:g} mm apart, random surface points) lies at least `padding`",
        "# inside a sphere of its own link: the radii include the padding. Every surface point",
        "# is closer than `padding` to a sample, so the spheres cover the whole surface; the",
        "# planner's checks subtract `padding` once more from sphere distances, as a margin.",
        "robot: panda",
        f"padding: {PADDING}  # metres: how far inside a sphere every sample lies (in the radii)",
        "links:",
    ]
    for f in fits:
        lines.append(f"  {f.link}:")
        for x, y, z, r in f.spheres:
            lines.append(f"    - [{x:.4f}, {y:.4f}, {z:.4f}, {r:.4f}]")
    path.write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=OUTPUT, help="YAML file to write")
    parser.add_argument(
        "--arm-target",
        type=float,
        default=ARM_TARGET * 1e3,
        help="largest bulge (mm) for panda_link1..7; other links scale it (default %(default)g)",
    )
    parser.add_argument("--curves", action="store_true", help="print worst bulge for each K")
    args = parser.parse_args(argv)

    import example_robot_data

    robot = example_robot_data.robots_loader.ROBOTS["panda"]().robot
    link_parts = load_link_parts(robot.model, robot.collision_model)

    print("lengths in mm. min cover: smallest r - |p - c| over all samples (at least the")
    print(f"padding, {PADDING * 1e3:g}); vtx cover: same over mesh vertices and box corners;")
    print("bulge: largest r - depth(c), an upper bound (exact for a convex solid); sampled:")
    print("largest distance of sampled sphere-surface points from the solid.")
    print(
        f"{'link':<18}{'K':>3}{'max r':>8}{'min cover':>11}{'vtx cover':>11}"
        f"{'bulge':>8}{'sampled':>9}{'target':>8}"
    )
    chosen = []
    for i, link in enumerate(LINKS):
        parts = link_parts[link]
        target = 1e-3 * args.arm_target * TARGET_RATIO.get(link, 1.0)
        fit, dense = fit_link(link, parts, target, SEED + 7919 * i)
        chosen.append(fit)
        vertices = np.concatenate([p.vertices for p in parts])
        cover = coverage_margin(dense, fit.spheres).min()
        vcover = coverage_margin(vertices, fit.spheres).min()
        if cover < PADDING - 1e-9:
            raise RuntimeError(f"{link}: a sample is only {cover * 1e3:.3f} mm inside")
        sampled = sampled_bulge(parts, fit.spheres).max()
        print(
            f"{link:<18}{len(fit.spheres):>3}{fit.spheres[:, 3].max() * 1e3:>8.1f}"
            f"{cover * 1e3:>11.2f}{vcover * 1e3:>11.2f}{fit.bulge.max() * 1e3:>8.1f}"
            f"{sampled * 1e3:>9.1f}{target * 1e3:>8.1f}",
            flush=True,
        )
        if args.curves:
            print("    K:bulge " + " ".join(f"{k}:{b * 1e3:.1f}" for k, b in fit.curve))
    total = sum(len(f.spheres) for f in chosen)
    worst = max(f.bulge.max() for f in chosen)
    print(f"total spheres: {total}; max bulge {worst * 1e3:.1f} mm")
    args.output.parent.mkdir(parents=True, exist_ok=True)
    write_yaml(args.output, chosen)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
