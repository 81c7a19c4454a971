"""Trajectory files a controller or a person takes: ROS JointTrajectory and CSV.

`write_joint_trajectory` writes the layout of ROS `trajectory_msgs/JointTrajectory`
(`joint_names`, and `points` with positions, velocities, accelerations and
`time_from_start` {sec, nanosec}) as YAML or JSON by the file's suffix, ready for
ros2_control's joint trajectory controller or MoveIt's execution; `read_joint_trajectory`
reads it back. `write_csv` writes one row per sample: time, then each joint's position
(and velocity and acceleration when timed).
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import yaml

from .errors import PlanningInputError
from .timing import TimedTrajectory


def joint_trajectory(joint_names, timed: TimedTrajectory, frame_id: str = "") -> dict:
    """The timed samples as a ROS JointTrajectory message (a plain dict)."""
    points = []
    for t, q, v, a in zip(
        timed.times, timed.positions, timed.velocities, timed.accelerations, strict=True
    ):
        ns = int(round(float(t) * 1e9))
        points.append(
            {
                "positions": [float(x) for x in q],
                "velocities": [float(x) for x in v],
                "accelerations": [float(x) for x in a],
                "effort": [],
                "time_from_start": {"sec": ns // 10**9, "nanosec": ns % 10**9},
            }
        )
    return {
        "header": {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id},
        "joint_names": list(joint_names),
        "points": points,
    }


def write_joint_trajectory(path: str | Path, joint_names, timed: TimedTrajectory) -> None:
    """A ROS JointTrajectory file: YAML for .yaml/.yml, JSON otherwise."""
    path = Path(path)
    message = joint_trajectory(joint_names, timed)
    if path.suffix.lower() in (".yaml", ".yml"):
        path.write_text(yaml.safe_dump(message, sort_keys=False))
    else:
        path.write_text(json.dumps(message, indent=1))


def read_joint_trajectory(path: str | Path):
    """(joint names, times (n,), positions, velocities, accelerations (n, D)) of a ROS
    JointTrajectory file written as YAML or JSON."""
    from .yamlio import read_yaml

    message = read_yaml(path, "joint trajectory")  # YAML reads JSON too
    try:
        points = message["points"]
        times = np.array(
            [p["time_from_start"]["sec"] + 1e-9 * p["time_from_start"]["nanosec"] for p in points]
        )
        fields = [
            np.array([p[k] for p in points], dtype=float)
            for k in ("positions", "velocities", "accelerations")
        ]
    except (KeyError, TypeError, ValueError) as exc:
        raise PlanningInputError(f"{path} is not a JointTrajectory: {exc}") from exc
    return (list(message["joint_names"]), times, *fields)


def write_csv(path: str | Path, joint_names, t, q, v=None, a=None, time_unit: str = "s") -> None:
    """One row per sample: t, then q of each joint, then dq and ddq when given."""
    columns = [f"t_{time_unit}", *joint_names]
    blocks = [np.asarray(t, dtype=float)[:, None], np.asarray(q, dtype=float)]
    for prefix, x in (("d_", v), ("dd_", a)):
        if x is not None:
            columns += [f"{prefix}{n}" for n in joint_names]
            blocks.append(np.asarray(x, dtype=float))
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(columns)
        writer.writerows(np.hstack(blocks).tolist())
