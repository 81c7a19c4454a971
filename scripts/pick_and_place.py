"""Pick a can off the counter and put it down elsewhere, every step certified and timed.

    python scripts/pick_and_place.py [--scene S.yaml] [--object can] [--place X Y]
        [--html pick_and_place.html] [--out DIR] [--no-show] [--seconds N]

From the counter-top request's start: to a pre-grasp pose above the object, a straight
approach down, grasp (the object becomes the hand's: it may touch the hand and fingers,
nothing else), a straight lift, the carry around the obstacles to the pre-place pose, a
straight descent, let go, a straight retreat. Prints one line per step (planning time,
certified motion time and clearance) and the time the whole task took to plan; writes
the whole task as one self-contained HTML playback with the end-effector trace, and
plays it in meshcat until Ctrl-C unless --no-show. Exits 1 if a step failed, 2 on bad
input.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import yaml

from rkhs_planner import PlanningInputError, Problem, load_problem, load_scene
from rkhs_planner.problem import request_spec
from rkhs_planner.tasks import pick_and_place
from rkhs_planner.timing import timed_result_dict

SCENE = Path(__file__).resolve().parent.parent / "scenes" / "countertop" / "pick_and_place.yaml"


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--scene", type=Path, default=SCENE, help="MoveIt planning-scene YAML")
    p.add_argument("--object", default="can", help="id of the upright box or cylinder to move")
    p.add_argument(
        "--place", type=float, nargs=2, default=(0.30, -0.25), metavar=("X", "Y"),
        help="where the object's centre goes (m, world frame)",
    )  # fmt: skip
    p.add_argument("--html", type=Path, default=Path("pick_and_place.html"))
    p.add_argument(
        "--out",
        type=Path,
        default=None,
        help="also write, per step NN_name: the timed trajectory (.json), its scene "
        "(.scene.yaml) and a request with its start, goal and held object (.request.yaml), "
        "for independent checks",
    )
    p.add_argument("--no-show", action="store_true", help="headless: no meshcat server")
    p.add_argument("--seconds", type=float, default=None, help="serve this long, then stop")
    return p


def write_steps(task, folder: Path) -> None:
    """Each timed step as a trajectory file with the scene and request it was planned in."""
    folder.mkdir(parents=True, exist_ok=True)
    for k, step in enumerate(s for s in task.steps if s.timing is not None):
        stem = folder / f"{k:02d}_{step.name.replace(' ', '_')}"
        traj = step.result.trajectory
        problem = Problem(step.robot, step.scene, traj.start, traj.goal, name=step.name)
        record = timed_result_dict(
            step.result, step.timing.timed, certificate=step.timing.certificate
        )
        Path(f"{stem}.json").write_text(json.dumps({"step": step.name, **record}, indent=1))
        step.scene.save(f"{stem}.scene.yaml")
        held = (step.held,) if step.held is not None else ()
        Path(f"{stem}.request.yaml").write_text(yaml.safe_dump(request_spec(problem, held)))


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        start = load_problem().start  # the counter-top request's start
        scene = load_scene(args.scene)
        task = pick_and_place(scene, start, args.object, args.place, robot=load_problem().robot)
    except PlanningInputError as exc:
        print(f"pick_and_place: error: {exc}", file=sys.stderr)
        return 2
    print(task.table())
    print(
        f"whole task: {'success' if task.success else 'failed: ' + task.message}; planned in "
        f"{task.planning_time:.3f} s (fresh plans, IK and certified timing of every step), "
        f"motion {task.motion_time:.2f} s"
    )
    from rkhs_planner.visualize import draw_task, export_task_html, serve

    if any(s.timing is not None for s in task.steps):
        export_task_html(task, args.html)
        print(f"playback: {args.html}")
    if args.out is not None:
        write_steps(task, args.out)
        print(f"steps: {args.out}/")
    if not args.no_show and any(s.timing is not None for s in task.steps):
        serve(lambda vis: draw_task(vis, task), seconds=args.seconds)
    return 0 if task.success else 1


if __name__ == "__main__":
    sys.exit(main())
