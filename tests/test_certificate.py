"""The continuous certificate: its motion bound holds on the meshes, it rejects motions that
collide only between checked states, and what the planner writes is certified."""

import numpy as np
import pinocchio as pin
import pytest

from rkhs_planner import load_problem
from rkhs_planner.certificate import _outline, inherited_bounds, segment_motion
from rkhs_planner.multistart import last_resort_seeds, plan_multistart
from rkhs_planner.robot import load_panda
from rkhs_planner.scene import parse_scene
from rkhs_planner.validation import CollisionChecker


def _mesh_points(robot, q, data, geometry_data, outlines):
    pin.updateGeometryPlacements(
        robot.model, data, robot.collision_model, geometry_data, robot.full_configuration(q)
    )
    return [
        outlines[g] @ geometry_data.oMg[g].rotation.T + geometry_data.oMg[g].translation
        for g in range(len(outlines))
    ]


@pytest.mark.parametrize("finger", [0.04, 0.065])
def test_no_mesh_point_moves_further_than_the_bound(finger):
    """Random pairs of nearby configurations, each motion sampled at 50 states: no vertex of
    any collision geometry gets further from where it started than the bound says."""
    robot = load_panda(finger)
    data, geometry_data = robot.model.createData(), pin.GeometryData(robot.collision_model)
    outlines = [_outline(g.geometry) for g in robot.collision_model.geometryObjects]
    rng = np.random.default_rng(1)
    worst = 0.0
    for _ in range(40):
        qa = rng.uniform(robot.lower, robot.upper)
        qb = np.clip(qa + rng.normal(0.0, 0.3, robot.dof), robot.lower, robot.upper)
        bound = np.abs(qb - qa) @ robot.motion_radii  # (G,)
        first = _mesh_points(robot, qa, data, geometry_data, outlines)
        for s in np.linspace(0.0, 1.0, 50)[1:]:
            now = _mesh_points(robot, qa + s * (qb - qa), data, geometry_data, outlines)
            for g, (p0, p1) in enumerate(zip(first, now, strict=True)):
                moved = np.linalg.norm(p1 - p0, axis=1).max()
                assert moved <= bound[g] + 1e-12
                if bound[g] > 0:
                    worst = max(worst, moved / bound[g])
    assert worst > 0.5  # the bound is not vacuous


def test_a_collision_between_two_states_is_found():
    """The arm swinging about joint 1 between two states on either side of a thin plate
    (0.4 mm) that only the fingers reach: both states are clear, the motion is not."""
    robot = load_panda()
    start = np.array([-0.25, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8])
    goal = start + np.array([0.5, 0, 0, 0, 0, 0, 0])
    plate = {
        "id": "plate",
        "primitives": [{"type": "box", "dimensions": [0.1, 0.0004, 0.03]}],
        "primitive_poses": [{"position": [0.485, 0.0, 0.5], "orientation": [0, 0, 0, 1]}],
    }
    checker = CollisionChecker(robot, parse_scene({"world": {"collision_objects": [plate]}}))
    assert checker.state_is_free(start)[0] and checker.state_is_free(goal)[0]
    report = checker.check_path(np.array([0.0, 1.0]), np.array([start, goal]), start, goal)
    assert not report.ok
    assert "between two checked states" in report.reason
    assert checker.pair_name(report.collision_pair).endswith("scene/plate")
    mid = start + report.collision_time * (goal - start)
    assert not checker.state_is_free(mid)[0]
    # the same motion with the plate moved out of reach is certified, with its clearance
    plate["primitive_poses"][0]["position"] = [0.485, 0.0, 0.3]
    checker = CollisionChecker(robot, parse_scene({"world": {"collision_objects": [plate]}}))
    report = checker.check_path(np.array([0.0, 1.0]), np.array([start, goal]), start, goal)
    assert report.ok and 0 < report.certified_clearance <= report.min_clearance


def _certified_states_are_free(problem, result, step=0.001):
    """The written polyline, densified to `step` rad per joint, state by state on the
    exact meshes."""
    checker = CollisionChecker(problem.robot, problem.scene)
    _, q = result.path()
    for a, b in zip(q[:-1], q[1:], strict=True):
        n = max(1, int(np.ceil(np.abs(b - a).max() / step)))
        for s in np.arange(n) / n:
            free, pair = checker.state_is_free(a + s * (b - a))
            if not free:
                return False, pair
    return True, ""


@pytest.mark.parametrize("number", [33, 49])
def test_former_false_successes_are_certified_or_failed(mbm_dir, number):
    """bookshelf_tall 33 and 49 were reported successful with a finger inside a shelf side
    between two grid states: now a success is the certified polyline, free at 0.001 rad."""
    folder = mbm_dir / "bookshelf_tall"
    problem = load_problem(
        folder / f"scene{number:04d}.yaml", folder / f"request{number:04d}.yaml", finger=0.065
    )
    result = plan_multistart(problem, extra_seeds=last_resort_seeds)
    assert result.success or "certif" in result.message or "collision" in result.message
    if result.success:
        assert result.certified_clearance > 0
        assert result.certified_clearance <= result.min_clearance + 1e-9
        free, pair = _certified_states_are_free(problem, result)
        assert free, pair
        written = result.to_dict()
        assert np.array_equal(np.asarray(written["q"]), result.path()[1])
        assert written["certified_clearance_m"] == result.certified_clearance


@pytest.fixture(scope="module")
def countertop_plan():
    problem = load_problem()
    return problem, plan_multistart(problem)


def test_inherited_bounds_stay_below_the_mesh_distances(countertop_plan):
    """A path near a certified one (resampled at other times and shifted by up to 2 mrad,
    as a timed path is) inherits bounds that no exact mesh distance undercuts."""
    problem, result = countertop_plan
    checker = CollisionChecker(problem.robot, problem.scene)
    report = result.validation
    assert report.inheritable_by(checker.model)
    rng = np.random.default_rng(4)
    t = np.sort(np.r_[0.0, rng.uniform(0.0, 1.0, 300), 1.0])
    Q = result.trajectory(t) + rng.uniform(-2e-3, 2e-3, (len(t), problem.robot.dof))
    move = segment_motion(Q, checker.motion_weights)
    bounds = inherited_bounds(
        report.path_states, report.vertex_bounds, Q, checker.motion_weights, move
    )
    pairs = np.arange(len(checker.pair_a))
    for k in rng.choice(len(Q), 12, replace=False):
        exact = checker.pair_distances(Q[k], pairs)
        assert np.all(bounds[k] <= exact + 1e-9)
    assert np.median(bounds) > 0.05  # not vacuous: most pairs keep most of their distance


def test_the_clearances_are_measured_when_read_and_survive_pickling(countertop_plan):
    import pickle

    _, result = countertop_plan
    report = pickle.loads(pickle.dumps(result.validation))
    assert report.clearances == result.validation.clearances
    assert 0 < report.certified_clearance <= report.min_clearance
    fresh = CollisionChecker(result.validation.checked_by.robot, result.validation.checked_by.scene)
    again = fresh.check(result.trajectory)
    assert callable(again.measured)  # not measured by the check itself
    assert again.min_clearance == pytest.approx(result.min_clearance, abs=1e-9)


def test_no_sphere_centre_moves_further_than_its_link_bound():
    """The sphere sampler's conservative advancement: along random straight joint motions,
    no sphere centre gets further from where it started than its link's bound
    (`Robot.link_motion_radii`), and the base link's spheres do not move."""
    robot = load_panda(0.065)
    start, size = robot.sphere_runs
    link = np.repeat(np.arange(start.size), size)
    radii = robot.link_motion_radii
    assert radii.shape == (robot.dof, start.size) and not radii[:, 0].any()
    rng = np.random.default_rng(2)
    worst = 0.0
    for _ in range(40):
        qa = rng.uniform(robot.lower, robot.upper)
        qb = np.clip(qa + rng.normal(0.0, 0.3, robot.dof), robot.lower, robot.upper)
        bound = (np.abs(qb - qa) @ radii)[link]  # (M,)
        Q = qa + np.linspace(0.0, 1.0, 50)[:, None] * (qb - qa)
        C = robot.sphere_centers(Q)
        moved = np.linalg.norm(C - C[0], axis=2).max(axis=0)
        assert np.all(moved <= bound + 1e-12)
        worst = max(worst, float((moved[bound > 0] / bound[bound > 0]).max()))
    assert worst > 0.5  # the bound is not vacuous


def test_the_local_motion_bound_holds_on_the_meshes_and_beats_the_global_one():
    """The certificate's per-segment motion bound (each geometry's distance from the axes
    where the segment starts, `CollisionModel.segment_motion`): along random straight
    motions no outline point of a geometry moves further than its scene pairs' bound, nor
    a geometry relative to another further than their self pair's; never above the global
    bound (`segment_motion` with `motion_weights`), and well below it at the median."""
    from rkhs_planner.collision import collision_model

    robot = load_panda(0.065)
    model = collision_model(robot, load_problem().scene)
    data, geometry_data = robot.model.createData(), pin.GeometryData(robot.collision_model)
    outlines = [_outline(g.geometry) for g in robot.collision_model.geometryObjects]
    first_pair = [int(np.flatnonzero(model.pair_a == g)[0]) for g in range(len(outlines))]
    own = np.flatnonzero(model.is_self)
    rng = np.random.default_rng(7)
    ratios = []
    for _ in range(30):
        qa = rng.uniform(robot.lower, robot.upper)
        qb = np.clip(
            qa + rng.normal(0.0, rng.choice([0.02, 0.3]), robot.dof), robot.lower, robot.upper
        )
        Q = np.stack([qa, qb])
        local = model.segment_motion(Q)[0]
        wide = segment_motion(Q, model.motion_weights)[0]
        assert np.all(local <= wide + 1e-12)
        ratios.append(local[first_pair].sum() / wide[first_pair].sum())
        start = _mesh_points(robot, qa, data, geometry_data, outlines)
        frames0 = [geometry_data.oMg[g].copy() for g in range(len(outlines))]
        for s in np.linspace(0.0, 1.0, 20)[1:]:
            now = _mesh_points(robot, qa + s * (qb - qa), data, geometry_data, outlines)
            frames = [geometry_data.oMg[g] for g in range(len(outlines))]
            for g, pair in enumerate(first_pair):
                assert np.linalg.norm(now[g] - start[g], axis=1).max() <= local[pair] + 1e-12
            for k in own:
                a, b = model.pair_a[k], model.pair_b[k]
                was = (start[b] - frames0[a].translation) @ frames0[a].rotation
                rel = (now[b] - frames[a].translation) @ frames[a].rotation
                assert np.linalg.norm(rel - was, axis=1).max() <= local[k] + 1e-12
    assert np.median(ratios) < 0.9


def test_a_far_path_is_certified_by_the_global_bound_and_reported_by_the_local_one():
    """A motion that stays far from the counter and from itself needs no local motion
    bound to be certified; its report still gives the clearance that the local bound
    certifies, which is the larger."""
    from rkhs_planner.certificate import certify, uncertified
    from rkhs_planner.trajectory import KernelTrajectory

    problem = load_problem()
    checker = CollisionChecker(problem.robot, problem.scene)
    start = problem.start
    goal = start + np.array([0.0, -0.3, 0.0, 0.0, 0.0, 0.0, 0.0])  # the shoulder lifts the arm
    line = KernelTrajectory.straight(start, goal, plan_multistart(problem).trajectory.kernel)
    report = checker.check(line, ends=(start, goal))
    assert report.ok
    t, Q = checker.dense_grid(line)
    wide = segment_motion(Q, checker.motion_weights)
    bound = checker.lower_bounds(Q, max(checker.exact_below, wide.max()))
    low = bound.min(axis=0)
    assert not uncertified(low, low, wide.max(axis=0)).any()  # the global bound does
    local = certify(checker, t, Q, bound, checker.model.segment_motion(Q))
    globally = certify(checker, t, Q, bound, wide)
    assert local.ok and globally.ok
    assert report.certified_clearance == local.measure()[0] > globally.measure()[0]


def test_a_verdict_refuses_what_the_dense_check_refuses_and_passes_what_it_passes(
    countertop_plan,
):
    """A verdict tests every VERDICT_STRIDE-th state first (a candidate that collides over
    a run of states is refused there); its verdict is the dense check's, on shrinks of a
    plan from the plan itself to the straight line through the cereal box, and some are
    refused by that first pass."""
    from rkhs_planner.settings import VERDICT_STRIDE

    problem, result = countertop_plan
    checker = CollisionChecker(problem.robot, problem.scene)
    ends = (problem.start, problem.goal)
    verdicts, strided = [], 0
    for factor in (1.0, 0.9, 0.75, 0.5, 0.25, 0.0):
        candidate = result.trajectory.scaled(factor)
        fast, full = checker.verdict(candidate, ends), checker.check(candidate, ends=ends)
        assert fast.ok == full.ok, factor
        verdicts.append(fast.ok)
        # the first pass measures no clearances (NaN); the full check's are its bounds
        strided += (
            not fast.ok and fast.states % VERDICT_STRIDE == 0 and np.isnan(fast.min_clearance)
        )
    assert verdicts[0] and not verdicts[-1] and strided > 0


def test_skipping_mesh_queries_that_cannot_certify_keeps_the_verdict(mbm_dir, monkeypatch):
    """`settings.CERTIFICATE_MESH_GAIN`: the meshes are queried only for a segment that the
    gain would certify. On bookshelf_tall 49 (a finger 30 um from a shelf side), the verdict
    on the plan's polyline is the same with every query made (an infinite gain), with the
    rule, and with no mesh query that could not certify (gain 0): a skipped query only
    costs bisection."""
    from rkhs_planner import certificate

    folder = mbm_dir / "bookshelf_tall"
    problem = load_problem(folder / "scene0049.yaml", folder / "request0049.yaml", finger=0.065)
    result = plan_multistart(problem, extra_seeds=last_resort_seeds)
    assert result.success
    t, q = result.path()
    reports = {}
    for gain in (np.inf, certificate.MESH_GAIN, 0.0):
        monkeypatch.setattr(certificate, "MESH_GAIN", gain)
        checker = CollisionChecker(problem.robot, problem.scene)
        reports[gain] = checker.check_path(t, q, problem.start, problem.goal)
    assert all(r.ok for r in reports.values())
    every, rule, none = reports.values()
    assert rule.exact_queries < every.exact_queries
    assert none.splits >= rule.splits
