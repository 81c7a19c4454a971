"""rkhs-planner: functional gradient motion planning in reproducing kernel Hilbert spaces.

from rkhs_planner import load_problem, plan
result = plan(load_problem())          # the default counter-top problem, multi-start
result = plan(load_problem(), method="single")  # the paper's single run
result.success, result.planning_time, result.save_json("trajectory.json")
"""

from .api import METHODS, load_problem, plan, plan_to_pose, warm_up
from .errors import PlanningInputError
from .kernels import GaussianRBF, MatrixKernel
from .memory import keep_freed_memory
from .optimizer import PlannerOptions
from .problem import Problem
from .result import PlanResult
from .robot import Robot, load_panda
from .scene import Scene, load_scene
from .trajectory import KernelTrajectory, Trajectory

keep_freed_memory()  # see `memory`: fewer page faults for the checks' arrays

__all__ = [
    "METHODS",
    "GaussianRBF",
    "KernelTrajectory",
    "Trajectory",
    "MatrixKernel",
    "PlanResult",
    "PlannerOptions",
    "PlanningInputError",
    "Problem",
    "Robot",
    "Scene",
    "load_panda",
    "load_problem",
    "load_scene",
    "plan",
    "plan_to_pose",
    "warm_up",
]
