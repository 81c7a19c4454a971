"""The short way in: load a problem from files, plan it."""

from __future__ import annotations

import warnings
from pathlib import Path

from .errors import PlanningWarning
from .problem import DEFAULT_REQUEST, DEFAULT_SCENE, Problem, load_request
from .robot import DEFAULT_FINGER, load_panda
from .scene import load_scene


def load_problem(
    scene: str | Path = DEFAULT_SCENE,
    request: str | Path = DEFAULT_REQUEST,
    finger: float | None = None,
) -> Problem:
    """A Problem from a MoveIt planning-scene file and a motion-plan-request file.

    The finger opening is the request's start state's (panda_finger_joint1/2), else the
    URDF default; a `finger` given here overrides it, with a PlanningWarning when the
    request says otherwise."""
    req = load_request(request, load_panda(DEFAULT_FINGER))
    if finger is None:
        finger = DEFAULT_FINGER if req.finger is None else req.finger
    elif req.finger is not None and abs(req.finger - finger) > 1e-9:
        warnings.warn(
            f"finger opening {finger:g} m overrides the request's {req.finger:g} m",
            PlanningWarning,
            stacklevel=2,
        )
    robot = load_panda(finger)
    return Problem(
        robot, load_scene(scene), req.start, req.goal, name=req.name, time_limit=req.time_limit
    )
