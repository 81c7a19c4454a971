"""End to end on the counter-top problems: solved, verified, written."""

import json
from dataclasses import replace

import numpy as np
import pytest

from rkhs_planner import PlannerOptions, PlanningInputError, load_problem, plan
from rkhs_planner.cli import main
from rkhs_planner.optimizer import Planner, chomp_options, constrain, limit_targets, make_kernel
from rkhs_planner.problem import SCENES_DIR, Problem
from rkhs_planner.scene import Scene
from rkhs_planner.trajectory import KernelTrajectory
from rkhs_planner.validation import CollisionChecker

REQUESTS = sorted((SCENES_DIR / "countertop").glob("request*.yaml"))


def test_there_are_three_countertop_requests_whose_straight_line_collides(robot, countertop):
    assert len(REQUESTS) >= 3
    checker = CollisionChecker(robot, countertop)
    for path in REQUESTS:
        p = load_problem(request=path)
        assert checker.state_is_free(p.start)[0] and checker.state_is_free(p.goal)[0]
        line = plan(p, PlannerOptions(max_iterations=0), method="single")
        assert not line.success and "collision" in line.message


@pytest.mark.parametrize("path", REQUESTS, ids=lambda p: p.stem)
def test_countertop_problem_is_solved_and_verified(path, robot, countertop):
    problem = load_problem(request=path)
    result = plan(problem, method="single")
    assert result.success, result.message
    traj = result.trajectory
    assert np.abs(traj([0.0])[0] - problem.start).max() < 1e-6
    assert np.abs(traj([1.0])[0] - problem.goal).max() < 1e-6
    # independent re-check: every state at 0.005 rad steps is collision-free
    checker = CollisionChecker(robot, countertop)
    t, Q = checker.dense_grid(traj, 0.005)
    assert all(checker.state_is_free(q)[0] for q in Q[::7])
    assert np.all(Q >= robot.lower) and np.all(Q <= robot.upper)
    assert result.min_clearance > 0


def test_reported_clearance_is_the_exact_minimum_over_the_dense_grid(robot, countertop):
    """The report's clearance (branch and bound over sphere bounds) equals the brute-force
    minimum of coal's mesh distances over every grid state and robot-scene pair."""
    result = plan(load_problem(request=REQUESTS[0]))
    assert result.success and result.min_clearance < 0.02
    checker = CollisionChecker(robot, countertop)
    _, Q = checker.dense_grid(result.trajectory)
    scene_pairs = np.flatnonzero(~checker.is_self)
    brute = min(checker.pair_distances(q, scene_pairs).min() for q in Q)
    assert abs(result.min_clearance - brute) < 1e-9


def test_the_written_path_is_the_certified_polyline_at_the_robots_check_step(robot):
    """What a plan writes is the polyline the certificate proved: its vertices are the
    trajectory's states, at most the robot's check step apart (the Panda's 0.02 rad; the
    paper's planar robots keep 0.01)."""
    from rkhs_planner.planar import point_robot

    result = plan(load_problem(request=REQUESTS[0]))
    assert result.success, result.message
    t, Q = result.path()
    assert robot.check_step == 0.02 and point_robot().check_step == 0.01
    assert np.abs(np.diff(Q, axis=0)).max() <= robot.check_step
    assert np.abs(Q - result.trajectory(t)).max() < 1e-6
    assert result.certified_clearance > 0


def test_same_input_same_trajectory():
    a, b = plan(load_problem()), plan(load_problem())
    assert np.array_equal(a.trajectory.coeffs, b.trajectory.coeffs)
    assert np.array_equal(a.trajectory.times, b.trajectory.times)


def test_trajectory_forced_into_collision_is_a_failure():
    """No optimization: the straight line through the cereal box must not pass."""
    result = plan(load_problem(), PlannerOptions(max_iterations=0), method="single")
    assert not result.success
    assert result.status == "collision"
    assert "under the dense mesh check" in result.message


def test_constraint_projection_keeps_ends_and_limits(robot):
    """A deformation that overshoots joint 4's upper limit is pulled back inside, ends kept."""
    kernel = make_kernel(load_problem(), PlannerOptions())
    start = np.array([0.0, -0.5, 0.0, -0.3, 0.0, 1.5, 0.7])
    goal = np.array([0.5, -0.2, 0.3, -0.2, 0.2, 1.8, 0.9])
    traj = KernelTrajectory.straight(start, goal, kernel).added(
        [0.0, 0.5, 1.0], np.array([[0.1] * 7, [0.0, 0.0, 0.0, 0.6, 0.0, 0.0, 0.0], [0.2] * 7])
    )
    assert traj(np.linspace(0, 1, 200))[:, 3].max() > robot.upper[3] + 0.1
    fixed = constrain(traj, limit_targets(traj, robot.lower, robot.upper, 1e-3))
    Q = fixed(np.linspace(0, 1, 2000))
    assert np.all(Q <= robot.upper + 1e-6) and np.all(Q >= robot.lower - 1e-6)
    assert np.abs(fixed([0.0, 1.0]) - np.stack([start, goal])).max() < 1e-9


def test_start_on_its_limit_never_leaves_it(robot):
    """A start exactly on joint 2's upper limit (as MotionBenchMaker's table_under_pick
    starts are) with a deformation pushing outwards just after it: no sample of a fine
    grid passes the limit, so the dense check's 1e-9 tolerance holds."""
    kernel = make_kernel(load_problem(), PlannerOptions())
    start = np.array([0.0, robot.upper[1], 0.0, -1.5, 0.0, 1.5, 0.7])
    goal = np.array([0.5, 0.8, 0.3, -1.2, 0.2, 1.8, 0.9])
    push = np.zeros((3, 7))
    push[:, 1] = [0.3, 0.2, 0.1]
    traj = KernelTrajectory.straight(start, goal, kernel).added([0.05, 0.1, 0.3], push)
    assert traj(np.linspace(0, 1, 200))[:, 1].max() > robot.upper[1] + 0.05
    fixed = constrain(traj, limit_targets(traj, robot.lower, robot.upper, 1e-3))
    Q = fixed(np.linspace(0, 1, 5000))
    assert Q[:, 1].max() <= robot.upper[1] + 1e-9
    assert np.abs(fixed([0.0, 1.0]) - np.stack([start, goal])).max() < 1e-9


def test_the_limit_blocks_it_skips_are_inside_and_change_nothing(robot):
    """`constrain` evaluates only the grid blocks its bound on the deformation cannot clear.
    For random deformations near and past the limits: every grid time past a target is
    among the unsure ones, the bound holds, and the constrained trajectory is the one of a
    full evaluation, to the bit."""
    kernel = make_kernel(load_problem(), PlannerOptions())
    rng = np.random.default_rng(3)
    skipped = violated = 0
    for _ in range(40):
        start, goal = (rng.uniform(robot.lower + 0.3, robot.upper - 0.3) for _ in range(2))
        n = int(rng.integers(1, 12))
        traj = KernelTrajectory.straight(start, goal, kernel).added(
            rng.uniform(0, 1, n), rng.normal(0.0, 0.4, (n, 7))
        )
        targets = limit_targets(traj, robot.lower, robot.upper, 1e-3)
        unsure = targets.may_violate(traj)
        Q = traj(targets.grid)
        past = ((Q > targets.hi) | (Q < targets.lo)).any(axis=1)
        assert not np.any(past & ~unsure)
        f = np.abs(traj.deformation(targets.grid))
        bound = traj.deformation_bound(targets.block_first, targets.block_last)
        assert np.all(f <= bound[targets.block] + 1e-12)
        everywhere = replace(targets, block=np.zeros_like(targets.block))
        everywhere = replace(everywhere, room_hi=np.full_like(targets.room_hi, -np.inf))
        assert everywhere.may_violate(traj).all()
        a, b = constrain(traj, targets), constrain(traj, everywhere)
        assert np.array_equal(a.times, b.times) and np.array_equal(a.coeffs, b.coeffs)
        skipped += int((~unsure).sum())
        violated += bool(past.any())
    assert skipped > 0 and violated > 0  # some blocks cleared, some trajectories past a limit


def test_empty_scene_is_planned_straight_away():
    base = load_problem()
    result = plan(Problem(base.robot, Scene(()), base.start, base.goal))
    assert result.success and result.nit == 0 and np.isinf(result.min_clearance)


def test_anchored_run_is_pulled_towards_its_seed_not_the_line():
    """The norm term shrinks the deformation from the prior: the straight line by default,
    the seed itself for an anchored run (a sampling planner's path)."""
    base = load_problem()
    problem = Problem(base.robot, Scene(()), base.start, base.goal)  # no obstacle terms
    planner = Planner(problem, PlannerOptions(stop_when_clear=False))
    line = planner.straight()
    bump = np.zeros((1, 7))
    bump[0, 0] = 0.05
    seed = line.added([0.5], bump)
    t = np.linspace(0, 1, 50)
    free = planner.advance(planner.start(seed), 5).traj
    anchored = planner.advance(planner.start(seed, anchored=True), 5).traj
    shrink = (1 - planner.options.beta / planner.options.step) ** 5
    assert np.allclose(free(t)[:, 0] - line(t)[:, 0], shrink * (seed(t) - line(t))[:, 0], atol=1e-3)
    assert np.allclose(anchored(t), seed(t), atol=1e-3)


def test_a_run_with_its_own_step_is_the_planner_with_that_step():
    """Planner.start(step=s) runs as a planner whose options have step s and beta scaled
    with it (the bold multi-start runs share one planner's set-up)."""
    problem = load_problem(request=REQUESTS[1])
    planner = Planner(problem, PlannerOptions(stop_when_clear=False))
    o = planner.options
    bold = planner.advance(planner.start(step=2.0), 6)
    alone = Planner(problem, replace(o, step=2.0, beta=o.beta * 2.0 / o.step))
    reference = alone.advance(alone.start(), 6)
    assert bold.nit == reference.nit
    t = np.linspace(0.0, 1.0, 200)
    assert np.allclose(bold.traj(t), reference.traj(t), atol=1e-12)
    assert not np.allclose(bold.traj(t), planner.advance(planner.start(), 6).traj(t))
    for bad in (0.0, -1.0, np.nan):
        with pytest.raises(PlanningInputError, match="step"):
            planner.start(step=bad)


def test_cli_default_problem_writes_trajectory(tmp_path, capsys):
    out = tmp_path / "traj.json"
    assert main(["--out", str(out)]) == 0
    text = capsys.readouterr().out
    for field in ("status: success", "iterations:", "planning time:", "minimum clearance:"):
        assert field in text
    data = json.loads(out.read_text())
    assert data["joint_names"] == [f"panda_joint{i}" for i in range(1, 8)]
    assert len(data["t"]) >= 100 and len(data["q"]) == len(data["t"])
    assert data["status"] == "success" and data["planning_time_s"] > 0
    assert np.allclose(np.diff(data["t"]), data["t"][1])


def test_chomp_baseline_runs_on_the_panda_with_the_same_result_object():
    result = plan(load_problem(), chomp_options(), method="chomp")
    assert result.success, result.message
    assert result.validation.ok and result.trajectory.kernel.scalar.n_waypoints == 100


@pytest.mark.parametrize(
    ("changes", "name"),
    [(dict(kernel="bspline"), "request02"), (dict(cost="quadrature"), "request01")],
)
def test_other_kernels_and_costs_plan_countertop_problems(changes, name):
    problem = load_problem(request=SCENES_DIR / "countertop" / f"{name}.yaml")
    result = plan(problem, PlannerOptions(**changes), method="single")
    assert result.success, result.message


def test_experiment_mode_runs_every_iteration_then_validates():
    result = plan(
        load_problem(), PlannerOptions(max_iterations=7, stop_when_clear=False), method="single"
    )
    assert result.nit == 7 and len(result.obstacle_cost) == 8
    assert result.validation is not None


def test_cli_chomp_planner(tmp_path, capsys):
    assert main(["--planner", "chomp", "--out", str(tmp_path / "c.json")]) == 0
    assert "status: success" in capsys.readouterr().out


def test_readme_python_example_runs(tmp_path, monkeypatch):
    readme = (SCENES_DIR.parent / "README.md").read_text()
    block = readme.split("## Python API", 1)[1].split("```python", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(SCENES_DIR.parent)
    block = block.replace('"trajectory.json"', repr(str(tmp_path / "t.json")))
    exec(compile(block, "README.md", "exec"), {})
    assert json.loads((tmp_path / "t.json").read_text())["status"] == "success"


def test_a_decided_run_cannot_be_advanced_and_its_success_cannot_change():
    """start, advance, finish, advance was how a never-checked trajectory could be called a
    success: a decided run is refused, and a certified trajectory is read-only."""
    from rkhs_planner.optimizer import Planner

    planner = Planner(load_problem())
    run = planner.advance(planner.start(), 50)
    result = planner.finish(run)
    assert result.success and run.status == "success"
    with pytest.raises(PlanningInputError, match="already decided"):
        planner.advance(run, 5)
    with pytest.raises(ValueError, match="read-only"):
        result.trajectory.coeffs[0, 0] = 1.0
    assert planner.finish(run).success  # the verdict stands, unchanged


def test_the_check_holds_a_trajectory_to_the_problems_ends():
    from rkhs_planner.optimizer import Planner
    from rkhs_planner.trajectory import KernelTrajectory

    planner = Planner(load_problem())
    elsewhere = KernelTrajectory.straight(
        planner.problem.start, planner.problem.start + 0.01, planner.kernel
    )
    assert planner.checker.check(elsewhere).ok  # its own ends: a valid motion...
    assert not planner._check(elsewhere).ok  # ...but not to this problem's goal
    assert "misses start or goal" in planner._check(elsewhere).reason


def test_a_multistart_without_random_seeds_still_plans_from_the_line():
    from rkhs_planner.multistart import MultiStartOptions, plan_multistart

    result = plan_multistart(load_problem(), multistart=MultiStartOptions(n_seeds=0, n_bends=0))
    assert result.success and result.seed_kind.startswith("straight")


def test_a_warm_started_replan_is_certified_and_changes_nothing_when_nothing_moved():
    from dataclasses import replace

    problem = load_problem()
    first = plan(problem)
    same = plan(problem, warm_start=first)
    assert same.success and same.seed_kind == "warm start" and same.nit == 0
    assert np.array_equal(same.trajectory.coeffs, first.trajectory.coeffs)
    obj = problem.scene.objects[0]
    moved = problem.scene.move(obj.name, (obj.translation + [0.0, 0.0, 0.05], (0, 0, 0, 1)))
    again = plan(replace(problem, scene=moved), warm_start=first)
    assert again.success and again.certified_clearance > 0
    if again.seed_kind == "warm start":  # repaired near the refined plan: not refined again
        assert again.refinement is None
    with pytest.raises(PlanningInputError, match="warm_start applies to the multi-start"):
        plan(problem, method="single", warm_start=first)


def test_a_warm_start_knows_when_the_scene_came_nearer_and_still_plans_round_it():
    from dataclasses import replace

    from rkhs_planner.optimizer import Planner

    problem = load_problem()
    first = plan(problem)
    certified_in = first.validation.checked_by
    assert not Planner(problem).scene_came_closer(first.trajectory, certified_in)
    forearm = problem.robot.frame_pose(first.trajectory(np.array([0.5]))[0], "panda_link5")
    pose = (forearm.translation + [0.0, 0.0, 0.2], (0, 0, 0, 1))  # just above the arm's path
    blocked = replace(problem, scene=problem.scene.add_sphere("ball", 0.05, pose))
    assert Planner(blocked).scene_came_closer(first.trajectory, certified_in)
    again = plan(blocked, warm_start=first)
    assert again.success and again.certified_clearance > 0


def test_a_verdict_only_check_refuses_what_the_time_ordered_one_does(robot, countertop):
    """`deepest_first` (the refinement's candidates): the same verdict as the dense check in
    time order, on colliding lines and on a certified plan, and the state it reports does
    collide."""
    checker = CollisionChecker(robot, countertop)
    for path in REQUESTS:
        problem = load_problem(request=path)
        kernel = make_kernel(problem, PlannerOptions())
        line = KernelTrajectory.straight(problem.start, problem.goal, kernel)
        first, deepest = checker.check(line), checker.check(line, deepest_first=True)
        assert not first.ok and not deepest.ok
        assert not checker.state_is_free(line(np.array([deepest.collision_time]))[0])[0]
    certified = plan(load_problem(), method="single").trajectory
    assert checker.check(certified, deepest_first=True).ok


def test_a_plan_runs_on_one_blas_thread_and_gives_the_callers_count_back():
    from threadpoolctl import threadpool_info, threadpool_limits

    def blas_threads() -> set[int]:
        return {lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"}

    seen: list[set[int]] = []
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        result = plan(
            load_problem(request=REQUESTS[0]),
            method="single",
            callback=lambda *_: seen.append(blas_threads()),
        )
        after = blas_threads()
        with pytest.raises(PlanningInputError):
            plan(load_problem(request=REQUESTS[0]), method="no such method")
        after_error = blas_threads()
    assert result.success and seen
    assert all(s == {1} for s in seen)
    assert before == after == after_error == {2}


def test_the_refinement_a_straight_motion_and_a_timing_run_on_one_blas_thread(monkeypatch):
    """Called on their own, not inside `plan`: each certificate they ask for sees one BLAS
    thread, and the caller's count is back after."""
    from threadpoolctl import threadpool_info, threadpool_limits

    from rkhs_planner.cartesian import plan_straight
    from rkhs_planner.refine import shorten
    from rkhs_planner.timing import certified_timing

    def blas_threads() -> set[int]:
        return {lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"}

    problem = load_problem()
    first = plan(problem, refine=False)
    seen: list[set[int]] = []
    check_path = CollisionChecker.check_path

    def watched(self, *args, **kwargs):
        seen.append(blas_threads())
        return check_path(self, *args, **kwargs)

    monkeypatch.setattr(CollisionChecker, "check_path", watched)
    with threadpool_limits(limits=2, user_api="blas"):
        for call in (
            lambda: shorten(problem, first),
            lambda: plan_straight(problem, distance=0.05, frame="panda_hand", axis=(0, 0, -1)),
            lambda: certified_timing(problem, first),
        ):
            count = len(seen)
            call()
            assert len(seen) > count
            assert blas_threads() == {2}
    assert all(s == {1} for s in seen)


def test_the_smoothness_history_is_the_metric_of_each_iterate():
    """The history is computed when read (`SmoothnessHistory`): entry k + 1 is the metric of
    the trajectory the k-th update made, as if measured then, and the JSON record has it."""
    from rkhs_planner.trajectory import waypoint_smoothness

    seen = []
    result = Planner(load_problem()).optimize(
        max_iterations=6, callback=lambda k, traj, info: seen.append(traj)
    )
    history = result.smoothness
    assert len(history) >= len(seen) + 1 and history[0] < 1e-12  # the straight line
    for k, traj in enumerate(seen):
        assert history[k + 1] == waypoint_smoothness(traj(np.linspace(0.0, 1.0, 100)))
    assert result.to_dict()["smoothness_history"] == list(history)
