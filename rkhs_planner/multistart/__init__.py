"""Multi-start: many cheap initial trajectories, optimized from the most promising one on.

Modules: `options` (MultiStartOptions), `seeds` (the own seeds: via points, bends, their
scores and order), `schedule` (`plan_multistart`: who gets the next iterations, warm
starts), `last_resorts` (seeds found otherwise: approach paths, sphere sampler, CHOMP,
RRT-Connect).
"""

from ..settings import RRT_STATES, RRT_TIME
from .last_resorts import (
    approach_path_seeds,
    last_resort_seeds,
    sphere_path_seeds,
    waypoint_seeds,
)
from .options import MultiStartOptions
from .schedule import WARM_START, Schedule, is_previous_plan, plan_multistart
from .seeds import random_seeds, seed_order, seed_scores, via_point_seeds

__all__ = [
    "RRT_STATES",
    "RRT_TIME",
    "WARM_START",
    "MultiStartOptions",
    "Schedule",
    "approach_path_seeds",
    "is_previous_plan",
    "last_resort_seeds",
    "plan_multistart",
    "random_seeds",
    "seed_order",
    "seed_scores",
    "sphere_path_seeds",
    "via_point_seeds",
    "waypoint_seeds",
]
