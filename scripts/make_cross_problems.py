"""Problems nobody has planned: each class's scene k with the start and goal of its problem
k + shift (cyclically), written as a folder of classes that `bench_mbm.py` reads.

    python scripts/make_cross_problems.py scenes/mbm_panda CROSS --shift 1
    python scripts/make_cross_problems.py scenes/mbm_panda REVERSED --shift 0 --reverse
    python scripts/make_cross_problems.py scenes/mbm_panda MOVED --shift 0 --jitter 0.01
    python scripts/make_cross_problems.py scenes/mbm_panda TURNED --shift 0 --turn 2
    python scripts/bench_mbm.py CROSS --planners rkhs,rrtconnect --workers 1

A MotionBenchMaker class places the same kinds of objects differently in every scene, so
a goal made for one scene is a new problem in another: often free, sometimes pressed
against an object where its own scene had room (the sweep rejects a start or goal in
collision, with the reason). Nothing was tuned on these. The files are copied unchanged,
except with `--reverse`: each request's start and joint goal are swapped, so the arm leaves
the shelf, box or cage it reached into (every sample problem starts at the same home pose);
with `--jitter M`, each scene's objects move together by one random offset, uniform in
[-M, M] m along each world axis (`--seed`), as the benchmark's generator places the same
furniture anew: the same starts and goals meet new clearances, and a goal the move presses
into an object is rejected as in collision; with `--turn D`, each scene also turns as one
body by a random yaw, uniform in [-D, D] degrees, about the vertical through its objects'
centroid (the generator turns its furniture about the vertical too).
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

import numpy as np
import yaml

from rkhs_planner.benchmark import find_problems
from rkhs_planner.errors import PlanningInputError
from rkhs_planner.yamlio import read_yaml


def reversed_request(request: Path) -> str:
    """The request's YAML with its start and its joint goal swapped: the arm joints of the
    start state take the goal's values (the other joints, the fingers, stay), and the goal
    the start's."""
    data = read_yaml(request, "request")
    try:
        joints = data["goal_constraints"][0]["joint_constraints"]
        goal = {c["joint_name"]: c["position"] for c in joints}
        state = data["start_state"]["joint_state"]
        start = dict(zip(state["name"], state["position"], strict=True))
        state["position"] = [goal.get(name, start[name]) for name in state["name"]]
        for c in joints:
            c["position"] = start[c["joint_name"]]
    except (KeyError, IndexError, TypeError, ValueError) as exc:
        raise PlanningInputError(f"{request}: no joint start and goal to swap ({exc})") from exc
    return yaml.safe_dump(data)


def moved_scene(scene: Path, offset: np.ndarray, yaw: float = 0.0) -> str:
    """The scene's YAML with its world collision objects moved as one rigid body: turned by
    `yaw` (rad) about the vertical axis through their poses' centroid, then moved by
    `offset` (m, world axes). Each object's `pose` where it has one, else each of its
    `primitive_poses`, is moved."""
    data = read_yaml(scene, "scene")
    try:
        poses = []
        for entry in (data.get("world") or {}).get("collision_objects") or []:
            poses += [entry["pose"]] if entry.get("pose") else entry.get("primitive_poses") or []
        if not poses:
            return yaml.safe_dump(data)
        positions = np.array([pose["position"] for pose in poses], dtype=float)
        if yaw:
            pivot = positions.mean(axis=0) * (1.0, 1.0, 0.0)
            c, s = np.cos(yaw), np.sin(yaw)
            turn = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
            moved = (positions - pivot) @ turn.T + pivot + offset
        else:  # not turned about the pivot: each position exactly its own plus the offset
            moved = positions + offset
        for pose, position in zip(poses, moved, strict=True):
            pose["position"] = [float(v) for v in position]
            if yaw:
                pose["orientation"] = _turned(pose.get("orientation") or [0, 0, 0, 1], yaw)
    except (AttributeError, KeyError, TypeError, ValueError) as exc:
        raise PlanningInputError(f"{scene}: no object poses to move ({exc})") from exc
    return yaml.safe_dump(data)


def _turned(quaternion: list, yaw: float) -> list[float]:
    """The orientation (x, y, z, w) turned by `yaw` (rad) about the world's vertical axis:
    the turn's quaternion times it."""
    x, y, z, w = (float(v) for v in quaternion)
    sz, cz = np.sin(yaw / 2.0), np.cos(yaw / 2.0)
    return [float(v) for v in (cz * x - sz * y, cz * y + sz * x, cz * z + sz * w, cz * w - sz * z)]


def write_cross(
    folder: Path,
    out: Path,
    shift: int,
    reverse: bool = False,
    jitter: float = 0.0,
    seed: int = 0,
    turn: float = 0.0,
) -> int:
    """Write the crossed problems of every class in `folder` into `out` (`reverse`: each
    with its start and goal swapped; `jitter` m and `turn` rad: each scene moved by a
    random offset and turned by a random yaw, `moved_scene`, drawn from `seed`); how
    many."""
    rng = np.random.default_rng(seed)
    by_class: dict[str, list[tuple[Path, Path]]] = {}
    for klass, scene, request in find_problems([folder]):
        by_class.setdefault(klass, []).append((scene, request))
    written = 0
    for klass, pairs in by_class.items():
        target = out / klass
        target.mkdir(parents=True, exist_ok=True)
        for k, (scene, _) in enumerate(pairs):
            request = pairs[(k + shift) % len(pairs)][1]
            if jitter > 0.0 or turn > 0.0:
                offset = rng.uniform(-jitter, jitter, 3) if jitter > 0.0 else np.zeros(3)
                yaw = rng.uniform(-turn, turn) if turn > 0.0 else 0.0
                moved = moved_scene(scene, offset, yaw)
                (target / f"scene{k + 1:04d}.yaml").write_text(moved)
            else:
                shutil.copyfile(scene, target / f"scene{k + 1:04d}.yaml")
            if reverse:
                (target / f"request{k + 1:04d}.yaml").write_text(reversed_request(request))
            else:
                shutil.copyfile(request, target / f"request{k + 1:04d}.yaml")
            written += 1
    return written


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("folder", type=Path, help="folder of problem classes (sceneNNNN, requestNNNN)")
    p.add_argument("out", type=Path, help="where to write the crossed classes")
    p.add_argument("--shift", type=int, default=1, help="request k + shift goes with scene k")
    p.add_argument("--reverse", action="store_true", help="swap each request's start and goal")
    p.add_argument(
        "--jitter",
        type=float,
        default=0.0,
        help="m: move each scene by a random offset within this along each axis",
    )
    p.add_argument(
        "--turn",
        type=float,
        default=0.0,
        help="degrees: turn each scene about the vertical by a random yaw within this",
    )
    p.add_argument("--seed", type=int, default=0, help="of the --jitter offsets and --turn yaws")
    args = p.parse_args(argv)
    if args.shift == 0 and not args.reverse and not args.jitter and not args.turn:
        p.error("--shift 0 gives the problems themselves (unless --reverse, --jitter or --turn)")
    if not np.isfinite(args.jitter) or args.jitter < 0.0:
        p.error(f"--jitter must be a distance >= 0, got {args.jitter}")
    if not 0.0 <= args.turn <= 180.0:
        p.error(f"--turn must be an angle in [0, 180] degrees, got {args.turn}")
    try:
        n = write_cross(args.folder, args.out, args.shift, args.reverse, args.jitter, args.seed,
                        np.radians(args.turn))  # fmt: skip
    except (PlanningInputError, OSError) as exc:
        print(f"make_cross_problems: {exc}", file=sys.stderr)
        return 2
    print(f"{n} problems written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
