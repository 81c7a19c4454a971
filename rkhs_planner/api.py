"""The short way in: load a problem from files, plan it."""

from __future__ import annotations

from pathlib import Path

from .problem import DEFAULT_REQUEST, DEFAULT_SCENE, Problem, load_request
from .robot import DEFAULT_FINGER, load_panda
from .scene import load_scene


def load_problem(
    scene: str | Path = DEFAULT_SCENE,
    request: str | Path = DEFAULT_REQUEST,
    finger: float = DEFAULT_FINGER,
) -> Problem:
    """A Problem from a MoveIt planning-scene file and a motion-plan-request file."""
    robot = load_panda(finger)
    req = load_request(request, robot)
    return Problem(
        robot, load_scene(scene), req.start, req.goal, name=req.name, time_limit=req.time_limit
    )
