"""Motion-time refinement: certified, never longer, deterministic, within its settings."""

from __future__ import annotations

import numpy as np
import pytest

from rkhs_planner import load_problem, plan
from rkhs_planner.errors import PlanningInputError
from rkhs_planner.refine import RefineOptions, optimal_duration, shorten, velocity_duration
from rkhs_planner.timing import PANDA_ACCELERATION_LIMIT, certified_timing
from rkhs_planner.validation import CollisionChecker

# Problems whose first certified plan bends further than it needs to (the refinement
# shrinks them) and one it leaves alone; from the tuning classes.
PROBLEMS = [("table_pick", 41), ("bookshelf_small", 50), ("table_under_pick", 7)]


def _problem(mbm_dir, klass: str, n: int):
    folder = mbm_dir / klass
    return load_problem(folder / f"scene{n:04d}.yaml", folder / f"request{n:04d}.yaml")


def _certified_motion(problem, result) -> float:
    """The result's timed motion (s), after asserting that its path and its timed samples
    are certified and within the limits."""
    again = CollisionChecker(problem.robot, problem.scene).check(
        result.trajectory, ends=(problem.start, problem.goal)
    )
    assert again.ok and result.certified_clearance > 0
    timed = certified_timing(problem, result)
    assert timed.certificate.ok and max(timed.timed.peak_ratios()) <= 1.0 + 1e-4
    return timed.timed.duration


@pytest.fixture(scope="module", params=PROBLEMS, ids=lambda p: f"{p[0]}-{p[1]}")
def planned(request, mbm_dir):
    problem = _problem(mbm_dir, *request.param)
    return problem, plan(problem, refine=False), plan(problem)


def test_the_refined_plan_is_certified_and_meets_its_ends(planned):
    problem, _, refined = planned
    assert refined.success and refined.certified_clearance > 0
    again = CollisionChecker(problem.robot, problem.scene).check(
        refined.trajectory, ends=(problem.start, problem.goal)
    )
    assert again.ok
    assert refined.refinement is not None and 0.0 < refined.refinement.factor <= 1.0
    assert refined.timings["refine"] > 0 and refined.planning_time >= refined.timings["refine"]


def test_refinement_never_lengthens_the_timed_motion(planned):
    problem, first, refined = planned
    before = certified_timing(problem, first)
    after = certified_timing(problem, refined)
    assert after.timed.duration <= before.timed.duration + 1e-9
    assert after.certificate.ok and max(after.timed.peak_ratios()) <= 1.0 + 1e-4
    assert after.result.success


def test_refinement_shortens_a_plan_that_bends_more_than_it_must(mbm_dir):
    problem = _problem(mbm_dir, "table_pick", 41)
    first, refined = plan(problem, refine=False), plan(problem)
    assert refined.refinement.factor < 1.0
    limits = (problem.robot.velocity_limit, PANDA_ACCELERATION_LIMIT)
    assert optimal_duration(refined.trajectory, *limits) < 0.95 * optimal_duration(
        first.trajectory, *limits
    )
    assert certified_timing(problem, refined).timed.duration < 0.95 * (
        certified_timing(problem, first).timed.duration
    )


def test_a_detouring_plan_is_shortcut_refitted_and_certified(mbm_dir):
    """table_under_pick 58's first plan leaves under the table with a bold step and
    detours: the refinement's shortcut (on the spheres, then refitted and optimized) cuts
    its timed motion by more than a third, and what it returns is certified."""
    problem = _problem(mbm_dir, "table_under_pick", 58)
    first, refined = plan(problem, refine=False), plan(problem)
    assert refined.refinement.shortcut
    motion = _certified_motion(problem, refined)
    assert motion < 0.67 * certified_timing(problem, first).timed.duration


def test_a_shortcut_that_already_clears_the_meshes_is_certified_before_a_step(mbm_dir):
    """cage 2's first plan follows a relaxed sphere path that detours. Its shortcut, drawn
    on the relaxed spheres, already clears the meshes: it is certified as it is, before the
    steps that would come ahead of its first check (`slack_after`) push it off the
    shortest way, and it is faster than the plan."""
    from rkhs_planner.refine import shortcut_refit

    folder = mbm_dir / "cage"
    problem = load_problem(folder / "scene0002.yaml", folder / "request0002.yaml", finger=0.065)
    first = plan(problem, refine=False)
    assert first.seed_kind == "sphere RRT path (relaxed)"
    robot = problem.robot
    before = optimal_duration(first.trajectory, robot.velocity_limit, robot.acceleration_limit)
    checker = CollisionChecker(robot, problem.scene)
    found = shortcut_refit(problem, first.trajectory, before, RefineOptions(), checker, None)
    assert found is not None
    result, duration = found
    assert result.success and result.nit == 0 and duration < before
    assert checker.check(result.trajectory, ends=(problem.start, problem.goal)).ok


def test_a_shrink_the_velocity_limits_alone_call_no_gain_is_kept(mbm_dir):
    """bookshelf_tall 11's bend moves only joints that are not the slowest: at full speed
    under the velocity limits its path is no slower than the line, but the bend costs
    acceleration, and the timed motion of the shrunk plan is shorter."""
    problem = _problem(mbm_dir, "bookshelf_tall", 11)
    first, refined = plan(problem, refine=False), plan(problem)
    vlim = problem.robot.velocity_limit
    assert velocity_duration(refined.trajectory, vlim) == pytest.approx(
        velocity_duration(first.trajectory, vlim), rel=1e-6
    )
    assert refined.refinement.factor < 1.0 or refined.refinement.joint_factors is not None
    assert certified_timing(problem, refined).timed.duration < 0.99 * (
        certified_timing(problem, first).timed.duration
    )


def test_the_joint_wise_shrink_takes_back_a_bend_the_uniform_shrink_cannot(mbm_dir):
    """box 14's plan bends joint 5 on its way, which the obstacle does not ask for, while
    the other joints' bend passes the box: the uniform shrink finds no shorter certified
    motion, the joint-wise one halves that joint's deformation and cuts the timed motion by
    more than a twentieth. Each joint of the result is its first plan's pulled toward the
    line by its own factor, so the joint limits hold."""
    problem = _problem(mbm_dir, "box", 14)
    first = plan(problem, refine=False)
    uniform = shorten(problem, first, RefineOptions(joint_candidates=0))
    assert uniform.refinement.factor == 1.0
    joint = shorten(problem, first, RefineOptions(candidates=0, shortcut_iterations=0))
    factors = np.array(joint.refinement.joint_factors)
    assert np.all((factors >= 0.0) & (factors <= 1.0)) and factors.min() < 1.0
    t = np.linspace(0.0, 1.0, 301)
    line = first.trajectory.seed(t)
    np.testing.assert_allclose(
        joint.trajectory(t) - line, (first.trajectory(t) - line) * factors, atol=1e-9
    )
    motion = _certified_motion(problem, joint)
    assert motion < 0.95 * certified_timing(problem, uniform).timed.duration


def test_a_plan_that_still_detours_takes_a_new_way_when_it_is_faster(mbm_dir):
    """table_under_pick 39's plan comes from the sphere sampler's path and detours even
    after its shortcut: the refinement's new path (another draw, refitted, optimized and
    certified, then shrunk) is faster by TOPP-RA's proxy, and the timed motion is shorter
    than without it; with no redraws, none replaces the plan's way."""
    problem = _problem(mbm_dir, "table_under_pick", 39)
    first = plan(problem, refine=False)
    kept = shorten(problem, first, RefineOptions(redraws=0))
    redrawn = shorten(problem, first)
    assert not kept.refinement.redrawn and redrawn.refinement.redrawn
    assert redrawn.refinement.proxy_duration_s < kept.refinement.proxy_duration_s
    motion = _certified_motion(problem, redrawn)
    assert motion < certified_timing(problem, kept).timed.duration


def test_the_new_way_drawn_ahead_in_the_background_is_the_one_drawn_in_place(mbm_dir):
    """The refinement starts the new way's draw on the other core while the shortcut is
    refitted: table_under_pick 39's new way is then the same, to the bit, as when drawn in
    the caller's thread."""
    from rkhs_planner.refine import optimal_duration, redrawn, redraws_of
    from rkhs_planner.validation import CollisionChecker

    problem = _problem(mbm_dir, "table_under_pick", 39)
    first = plan(problem, refine=False)
    options, checker = RefineOptions(), CollisionChecker(problem.robot, problem.scene)
    limits = problem.robot.velocity_limit, problem.robot.acceleration_limit
    duration = optimal_duration(first.trajectory, *limits)
    in_place = redrawn(problem, first.trajectory, duration, options, checker, None)
    ahead = redraws_of(problem, options, None)
    ahead.start()
    drawn_ahead = redrawn(problem, first.trajectory, duration, options, checker, None, ahead)
    ahead.close()
    assert in_place is not None and drawn_ahead is not None
    assert np.array_equal(in_place[0].trajectory.coeffs, drawn_ahead[0].trajectory.coeffs)
    assert np.array_equal(in_place[0].trajectory.times, drawn_ahead[0].trajectory.times)


def test_a_candidate_that_collides_where_an_earlier_one_did_is_refused_there(mbm_dir):
    """The shrinks test where their earlier candidates collided first: the line under
    table_under_pick 7's table top, refused by the full verdict, is refused again at that
    witness, on the same pair, and the certified plan still passes with the witness given:
    the witnesses change no verdict."""
    problem = _problem(mbm_dir, "table_under_pick", 7)
    first = plan(problem, refine=False)
    checker = CollisionChecker(problem.robot, problem.scene)
    line = first.trajectory.scaled(0.0)
    refused = checker.verdict(line, problem.ends(line))
    assert not refused.ok and refused.collision_pair is not None
    witness = (refused.collision_time, refused.collision_pair)
    again = checker.verdict(line, problem.ends(line), witnesses=[witness])
    assert not again.ok and again.collision_pair == refused.collision_pair
    kept = checker.verdict(first.trajectory, problem.ends(line), witnesses=[witness])
    assert kept.ok and checker.verdict(first.trajectory, problem.ends(line)).ok


def test_the_repair_shrinks_past_the_obstacle_that_stopped_the_shrink(mbm_dir):
    """table_pick 42's uniform shrink stops short of the line (at 0.9375) where an obstacle
    is in the way: the repair halves the deformation and optimizes the parts that then
    collide back out, and the timed motion is shorter than the shrink's by more than 2%,
    still certified; without repair iterations (the default) the refinement is the
    shrink's. The shrinks and the repair alone (no shortcut, no new way: here the shortcut
    finds a way the repair does not better)."""
    problem = _problem(mbm_dir, "table_pick", 42)
    first = plan(problem, refine=False)
    shrunk = shorten(problem, first, RefineOptions(shortcut_iterations=0))
    repaired = shorten(problem, first, RefineOptions(shortcut_iterations=0, repair_iterations=8))
    assert shrunk.refinement.factor > 0.0  # stopped short of the line
    assert not shrunk.refinement.repaired and repaired.refinement.repaired
    assert repaired.refinement.proxy_duration_s < shrunk.refinement.proxy_duration_s
    motion = _certified_motion(problem, repaired)
    assert motion < 0.98 * certified_timing(problem, shrunk).timed.duration


def test_refinement_is_deterministic(mbm_dir):
    problem = _problem(mbm_dir, "bookshelf_small", 50)
    a, b = plan(problem), plan(problem)
    assert np.array_equal(a.trajectory.coeffs, b.trajectory.coeffs)
    assert a.refinement.to_dict() == b.refinement.to_dict()


def test_refinement_leaves_failed_plans_and_sampled_paths_alone():
    problem = load_problem()
    failed = plan(problem, method="single", time_limit=1e-4)
    assert not failed.success and shorten(problem, failed) is failed
    sampled = plan(problem, method="rrtconnect", rrt_time=2.0, refine=True)
    assert sampled.success and sampled.refinement is None


def test_zero_candidates_keep_the_plan_and_a_past_deadline_cuts_the_search(planned):
    problem, first, _ = planned
    nothing = RefineOptions(
        candidates=0, shortcut_iterations=0, repair_iterations=0, joint_candidates=0
    )
    kept = shorten(problem, first, nothing)
    assert kept.refinement.factor == 1.0 and kept.trajectory is first.trajectory
    cut = shorten(problem, first, deadline=0.0)
    assert cut.refinement.cut_by_time_limit and cut.trajectory is first.trajectory


@pytest.mark.parametrize(
    "kwargs",
    [
        {"candidates": -1},
        {"candidates": 2.5},
        {"min_gain": 1.0},
        {"min_gain": -0.1},
        {"detour": 0.5},
        {"shortcut_iterations": -1},
        {"repair_iterations": -1},
        {"repair_iterations": 2.5},
        {"joint_candidates": -1},
        {"joint_candidates": 1.5},
        {"redraws": -1},
        {"redraws": True},
        {"redraw_samples": 0},
    ],
)
def test_impossible_refine_settings_are_refused(kwargs):
    with pytest.raises(PlanningInputError, match="candidates|min_gain|_iterations|redraws"):
        RefineOptions(**kwargs)


def test_refine_must_be_options_or_a_flag():
    with pytest.raises(PlanningInputError, match="refine must be"):
        plan(load_problem(), refine="yes")


def test_the_refinement_is_in_the_trajectory_file(planned, tmp_path):
    _, _, refined = planned
    record = refined.to_dict()
    assert record["refinement"]["factor"] == refined.refinement.factor
    assert (
        "original" not in record["refinement"] and "original_validation" not in record["refinement"]
    )
