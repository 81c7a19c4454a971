"""Time limits: from the API and from the request's allowed_planning_time, they cut the
search short and the result says so; impossible limits are refused."""

import numpy as np
import pytest
import yaml

from rkhs_planner import PlanningInputError, load_problem
from rkhs_planner.benchmark import warm_up
from rkhs_planner.multistart import MultiStartOptions, last_resort_seeds, plan_multistart
from rkhs_planner.optimizer import plan

TOLERANCE = 0.02  # s past the limit a plan may end (the target)


def _hard(mbm_dir):
    """cage/0013: no seed of its own clears it, and its plan takes the sphere sampler's
    relaxed retries: 0.18-0.22 s here, 0.14-0.15 s with the draws in the background
    (faster since the sampler's state check became its edge loop's body, so the longer
    limit below is 0.09 s, no longer 0.15)."""
    folder = mbm_dir / "cage"
    return folder / "scene0013.yaml", folder / "request0013.yaml"


@pytest.mark.parametrize("limit", [0.05, 0.09])
@pytest.mark.parametrize("background", [False, True])
def test_a_hard_plan_stops_at_its_time_limit(mbm_dir, limit, background):
    """Also with the sphere sampler drawing in background threads, which the plan halts."""
    warm_up(0.065)  # numba's compilation and the robot's hulls are not this plan's time
    problem = load_problem(*_hard(mbm_dir), finger=0.065)
    ms = MultiStartOptions(background_draws=background)
    result = plan_multistart(problem, None, ms, last_resort_seeds, time_limit=limit)
    assert not result.success and result.status == "time_limit"
    assert f"time limit of {limit:g} s reached" in result.message
    assert result.planning_time <= limit + TOLERANCE
    assert np.allclose(result.trajectory(np.array([0.0, 1.0])), [problem.start, problem.goal])


def test_the_requests_allowed_planning_time_is_honoured(mbm_dir, tmp_path):
    warm_up(0.065)
    scene, request = _hard(mbm_dir)
    spec = yaml.safe_load(request.read_text())
    spec["allowed_planning_time"] = 0.05
    short = tmp_path / "request.yaml"
    short.write_text(yaml.safe_dump(spec))
    problem = load_problem(scene, short, finger=0.065)
    assert problem.time_limit == 0.05
    result = plan_multistart(problem, extra_seeds=last_resort_seeds)
    assert result.status == "time_limit" and result.planning_time <= 0.05 + TOLERANCE
    single = plan(problem)  # the single run honours it too
    assert single.planning_time <= 0.05 + TOLERANCE


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf"), True])
def test_impossible_time_limits_are_refused(bad):
    problem = load_problem()
    with pytest.raises(PlanningInputError, match="time limit"):
        plan_multistart(problem, time_limit=bad)
    with pytest.raises(PlanningInputError, match="time limit"):
        plan(problem, time_limit=bad)


def test_a_generous_limit_changes_nothing():
    problem = load_problem()
    free, limited = plan_multistart(problem), plan_multistart(problem, time_limit=30.0)
    assert free.success and limited.success
    assert np.array_equal(free.trajectory.coeffs, limited.trajectory.coeffs)


def test_a_plan_reports_the_time_of_each_phase_it_ran(mbm_dir, tmp_path):
    """What a slow plan spent its time on: the multi-start's phases in the order they ran,
    together at most its planning time, and written to the trajectory file."""
    import json

    warm_up(0.065)
    problem = load_problem(*_hard(mbm_dir), finger=0.065)
    result = plan_multistart(problem, extra_seeds=last_resort_seeds, time_limit=0.3)
    phases = list(result.phases)
    assert phases[:2] == ["warm start", "first round"]
    assert phases == [p for p in PHASES if p in phases]
    assert all(t >= 0.0 for t in result.phases.values())
    assert result.phases["first round"] > 0.1  # its seeds and the last resorts it reached
    assert sum(result.phases.values()) <= result.planning_time
    result.save_json(tmp_path / "t.json")
    assert json.loads((tmp_path / "t.json").read_text())["phases_s"] == result.phases


PHASES = [
    "warm start",
    "first round",
    "last resorts",
    "bold runs",
    "later rounds",
    "final last resorts",
]


def test_a_check_asked_for_past_its_deadline_is_undecided_at_once(mbm_dir):
    """The dense check and certificate of a path are not begun once the deadline has
    passed: the report is undecided (`timed_out`), not a verdict."""
    import time

    from rkhs_planner.optimizer import PlannerOptions, make_kernel
    from rkhs_planner.trajectory import KernelTrajectory
    from rkhs_planner.validation import CollisionChecker

    problem = load_problem(*_hard(mbm_dir), finger=0.065)
    checker = CollisionChecker(problem.robot, problem.scene)
    kernel = make_kernel(problem, PlannerOptions())
    line = KernelTrajectory.straight(problem.start, problem.goal, kernel)
    decided = checker.check(line)
    assert not decided.ok and not decided.timed_out  # the line crosses the cage
    late = checker.check(line, deadline=time.perf_counter() - 1e-3)
    assert not late.ok and late.timed_out and late.states == 0


def test_a_deadline_that_passes_inside_a_check_stops_it_undecided(mbm_dir):
    """A check begun before the deadline stops once it passes between its stages (the
    screen of every 8th state, the spheres and hulls, the mesh tests state by state, the
    certificate): undecided, not a verdict, whichever way the path would have gone."""
    import time

    from rkhs_planner.validation import CollisionChecker

    problem = load_problem(*_hard(mbm_dir), finger=0.065)
    checker = CollisionChecker(problem.robot, problem.scene)
    certified = plan(problem).trajectory
    for path in (certified, certified.straight(problem.start, problem.goal, certified.kernel)):
        t, Q = checker.dense_grid(path)
        for deepest_first in (False, True):
            decided = checker.check_path(t, Q, problem.start, problem.goal,
                                         deepest_first=deepest_first)  # fmt: skip
            late = checker.check_path(t, Q, problem.start, problem.goal,
                                      deadline=time.perf_counter() - 1e-3,
                                      deepest_first=deepest_first)  # fmt: skip
            assert not decided.timed_out
            assert late.timed_out and not late.ok
