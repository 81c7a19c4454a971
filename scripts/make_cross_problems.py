"""Problems nobody has planned: each class's scene k with the start and goal of its problem
k + shift (cyclically), written as a folder of classes that `bench_mbm.py` reads.

    python scripts/make_cross_problems.py scenes/mbm_panda CROSS --shift 1
    python scripts/make_cross_problems.py scenes/mbm_panda REVERSED --shift 0 --reverse
    python scripts/make_cross_problems.py scenes/mbm_panda MOVED --shift 0 --jitter 0.01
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
into an object is rejected as in collision.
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


def moved_scene(scene: Path, offset: np.ndarray) -> str:
    """The scene's YAML with every world collision object moved by `offset` (m, world
    axes): its `pose` where it has one, else each of its `primitive_poses`."""
    data = read_yaml(scene, "scene")
    try:
        for entry in (data.get("world") or {}).get("collision_objects") or []:
            poses = [entry["pose"]] if entry.get("pose") else entry.get("primitive_poses") or []
            for pose in poses:
                pose["position"] = [
                    float(v + d) for v, d in zip(pose["position"], offset, strict=True)
                ]
    except (AttributeError, KeyError, TypeError, ValueError) as exc:
        raise PlanningInputError(f"{scene}: no object poses to move ({exc})") from exc
    return yaml.safe_dump(data)


def write_cross(
    folder: Path,
    out: Path,
    shift: int,
    reverse: bool = False,
    jitter: float = 0.0,
    seed: int = 0,
) -> int:
    """Write the crossed problems of every class in `folder` into `out` (`reverse`: each
    with its start and goal swapped; `jitter` m: each scene moved by a random offset,
    `moved_scene`, drawn from `seed`); how many."""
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
            if jitter > 0.0:
                offset = rng.uniform(-jitter, jitter, 3)
                (target / f"scene{k + 1:04d}.yaml").write_text(moved_scene(scene, offset))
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
    p.add_argument("--seed", type=int, default=0, help="of the --jitter offsets")
    args = p.parse_args(argv)
    if args.shift == 0 and not args.reverse and not args.jitter:
        p.error("--shift 0 gives the problems themselves (unless --reverse or --jitter)")
    if not np.isfinite(args.jitter) or args.jitter < 0.0:
        p.error(f"--jitter must be a distance >= 0, got {args.jitter}")
    try:
        n = write_cross(args.folder, args.out, args.shift, args.reverse, args.jitter, args.seed)
    except (PlanningInputError, OSError) as exc:
        print(f"make_cross_problems: {exc}", file=sys.stderr)
        return 2
    print(f"{n} problems written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
