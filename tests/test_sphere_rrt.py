"""The compiled RRT-Connect over the body spheres: deterministic, and its paths collide with
the exact meshes only where its own spheres do (near an end, where they may penetrate as
deep as they do there)."""

import numpy as np
import pytest

from rkhs_planner import load_problem, sphere_rrt
from rkhs_planner.sphere_rrt import RELAX, SphereModel, sphere_rrt_connect
from rkhs_planner.validation import CollisionChecker

PROBLEMS = [("box", 30), ("box", 51), ("table_pick", 7), ("bookshelf_thin", 12)]


def _problem(mbm_dir, cls, i):
    folder = mbm_dir / cls
    return load_problem(folder / f"scene{i:04d}.yaml", folder / f"request{i:04d}.yaml", 0.065)


@pytest.mark.parametrize("cls, i", PROBLEMS)
def test_sphere_paths_collide_with_the_meshes_only_where_their_spheres_do(mbm_dir, cls, i):
    problem = _problem(mbm_dir, cls, i)
    model = SphereModel(problem)
    found = sphere_rrt_connect(problem, seed=1, model=model)
    assert found.found, found.message
    W = found.waypoints
    assert np.allclose(W[0], problem.start) and np.allclose(W[-1], problem.goal)
    assert all(model.edge_free(a, b) for a, b in zip(W[:-1], W[1:], strict=True))
    checker = CollisionChecker(problem.robot, problem.scene)
    ends = np.stack([problem.start, problem.goal])
    for a, b in zip(W[:-1], W[1:], strict=True):
        for s in np.linspace(0.0, 1.0, 40):
            q = a + s * (b - a)
            if not checker.state_is_free(q)[0]:
                near_end = np.abs(q - ends).max(axis=1).min() < RELAX
                assert near_end and model.sphere_depths(q).min() < 0.0


def test_corner_cuts_shorten_the_sampler_paths(mbm_dir, monkeypatch):
    """The same search with and without the partial shortcuts: cutting corners never
    lengthens a path, and on these problems shortens them by a twentieth at least in all
    (0.92 of the length at RANGE_SHARE 0.1, whose shorter edges leave fewer long detours
    to the vertex shortcuts than 0.2 did, where it was 0.88)."""

    def length(W):
        return float(np.linalg.norm(np.diff(W, axis=0), axis=1).sum())

    cut, kept = 0.0, 0.0
    for cls, i in PROBLEMS:
        problem = _problem(mbm_dir, cls, i)
        with_cuts = sphere_rrt_connect(problem, seed=1)
        monkeypatch.setattr(sphere_rrt, "CORNER_CUTS", 0)
        without = sphere_rrt_connect(problem, seed=1)
        monkeypatch.undo()
        assert with_cuts.samples == without.samples  # the same search before the cuts
        assert length(with_cuts.waypoints) <= length(without.waypoints) + 1e-12
        cut, kept = cut + length(with_cuts.waypoints), kept + length(without.waypoints)
    assert cut < 0.95 * kept


def test_sphere_search_is_deterministic_and_stops_at_its_budget(mbm_dir):
    problem = _problem(mbm_dir, "box", 30)
    a, b = sphere_rrt_connect(problem, seed=4), sphere_rrt_connect(problem, seed=4)
    assert a.found and np.array_equal(a.waypoints, b.waypoints) and a.samples == b.samples
    hard = _problem(mbm_dir, "cage", 6)  # no sphere path: the spheres close the way in
    capped = sphere_rrt_connect(hard, seed=1, max_samples=300)
    assert not capped.found and capped.samples == 300 and "300 samples" in capped.message


def test_the_relaxed_model_opens_a_way_the_covering_spheres_close(mbm_dir):
    """cage 6: the covering spheres close the way into the cage within the last resorts'
    budget for them; spheres RELAXED_SHRINK smaller find it within theirs, and the plan
    refined from that path against the meshes is certified."""
    from rkhs_planner import plan
    from rkhs_planner.settings import SPHERE_SAMPLES
    from rkhs_planner.sphere_rrt import RELAXED_SHRINK

    problem = _problem(mbm_dir, "cage", 6)
    covering = sphere_rrt_connect(problem, seed=1, max_samples=SPHERE_SAMPLES[0])
    relaxed = sphere_rrt_connect(
        problem, seed=2, max_samples=SPHERE_SAMPLES[1], model=SphereModel(problem, RELAXED_SHRINK)
    )
    assert not covering.found and relaxed.found
    result = plan(problem)
    assert result.success and result.seed_kind == "sphere RRT path (relaxed)"
    assert result.certified_clearance > 0


def test_a_grazing_sphere_path_is_tried_as_it_is_within_its_own_split_bound(mbm_dir):
    """cage 20's first relaxed sphere path grazes a bar: within the refinement's bound on
    bisections (REFINE_MAX_SPLITS) its certificate stays undecided, and a refused path cost
    four more draws (0.6 s); within the trial's bound (TRIAL_MAX_SPLITS) the certificate
    settles it, and the plan passes it as it is, before a step."""
    from rkhs_planner import plan
    from rkhs_planner.optimizer import Planner
    from rkhs_planner.sampling import kernel_seed
    from rkhs_planner.settings import REFINE_MAX_SPLITS, SPHERE_SAMPLES, TRIAL_MAX_SPLITS
    from rkhs_planner.sphere_rrt import RELAXED_SHRINK

    problem = _problem(mbm_dir, "cage", 20)
    found = sphere_rrt_connect(
        problem, seed=2, max_samples=SPHERE_SAMPLES[1], model=SphereModel(problem, RELAXED_SHRINK)
    )
    assert found.found, found.message
    planner = Planner(problem)
    seed = kernel_seed(problem, found.waypoints, planner.kernel)
    ends = problem.ends(seed)
    refused = planner.checker.verdict(seed, ends, max_splits=REFINE_MAX_SPLITS)
    assert not refused.ok and "could not be certified" in refused.reason
    tried = planner.checker.verdict(seed, ends, max_splits=TRIAL_MAX_SPLITS)
    assert tried.ok and REFINE_MAX_SPLITS < tried.splits <= TRIAL_MAX_SPLITS
    result = plan(problem, refine=False)
    assert result.success and result.seed_kind == "sphere RRT path (relaxed)"
    assert result.nit == 0 and result.seeds_tried == 5


def test_an_anchored_run_that_swings_is_damped_until_certified(mbm_dir):
    """cage 51's first relaxed sphere path: the max reduce's worst points switch between
    two sets and its run's obstacle cost swings. Each rise doubles the divisor of the next
    step (settings.ANCHORED_DAMPING_MAX), and the run is certified within its quantum,
    where undamped it swung for the whole quantum and three more draws were needed."""
    from rkhs_planner import plan
    from rkhs_planner.multistart import MultiStartOptions

    result = plan(_problem(mbm_dir, "cage", 51), refine=False)
    assert result.success and result.seed_kind == "sphere RRT path (relaxed)"
    assert result.seeds_tried == 5 and result.nit <= MultiStartOptions().quantum
    costs = result.obstacle_cost
    assert np.any(np.diff(costs) > 0.0)


def test_an_edge_is_judged_as_its_states_at_the_workspace_step_are(mbm_dir):
    """Conservative advancement skips the states a checked state's clearance covers; the
    verdict on an edge is still that of checking every state WORKSPACE_STEP apart."""
    from rkhs_planner.sphere_rrt import WORKSPACE_STEP

    problem = _problem(mbm_dir, "cage", 57)
    model = SphereModel(problem)
    rng = np.random.default_rng(3)
    verdicts = []
    for _ in range(60):
        a = rng.uniform(model.lower, model.upper)
        while not model.state_free(a):
            a = rng.uniform(model.lower, model.upper)
        b = a + rng.uniform(-0.6, 0.6, a.size)
        n = max(1, int(np.ceil(np.abs(b - a) @ model.speed / WORKSPACE_STEP)))
        dense = all(model.state_free(a + (i / n) * (b - a)) for i in range(1, n + 1))
        assert model.edge_free(a, b) == dense
        verdicts.append(dense)
    assert 0 < sum(verdicts) < len(verdicts)  # both verdicts were tested


def test_a_self_pairs_spheres_move_apart_no_faster_than_its_motion_bound(mbm_dir):
    """The edge check's skip for a self pair counts only the joints that move one of its
    links and not the other (`SphereModel.pair_speed`); over random small motions no two
    of the pair's spheres come nearer or go farther by more than that bound, and the
    bound is not loose by half (the old sum of both links' motions was, by up to 12x)."""
    problem = _problem(mbm_dir, "cage", 57)
    model, robot = SphereModel(problem), problem.robot
    spheres, (start, size) = robot.spheres, robot.sphere_runs
    rng = np.random.default_rng(0)
    Q = rng.uniform(model.lower, model.upper, (300, model.lower.size))
    dQ = rng.uniform(-0.05, 0.05, Q.shape)
    before, after = (
        robot.points(robot.joint_placements(X), spheres.joint, spheres.center) for X in (Q, Q + dQ)
    )
    tightest = 0.0
    for g, (a, b) in enumerate(zip(*model.self_pairs[:2], strict=True)):
        ia, ib = np.arange(start[a], start[a] + size[a]), np.arange(start[b], start[b] + size[b])
        gap0 = np.linalg.norm(before[:, ia, None] - before[:, None, ib], axis=-1)
        gap1 = np.linalg.norm(after[:, ia, None] - after[:, None, ib], axis=-1)
        change = np.abs(gap1 - gap0).max(axis=(1, 2))
        bound = np.abs(dQ) @ model.pair_speed[g]
        assert np.all(change <= bound + 1e-12)
        tightest = max(tightest, float((change / np.maximum(bound, 1e-300)).max()))
    assert tightest > 0.5


def test_the_nearest_node_is_the_first_of_least_distance():
    """The sampler's nearest-node scan (by joint, vectorized) picks the node a plain
    node-by-node search picks, the first of equal distances included: the search, and so
    every path, does not depend on how the scan is laid out."""
    rng = np.random.default_rng(11)
    nodes = rng.uniform(-3.0, 3.0, (500, 7))
    nodes[300] = nodes[120]  # a tie: the earlier node wins
    columns = np.ascontiguousarray(nodes.T)
    dist = np.empty(len(nodes))
    for q in [*rng.uniform(-3.0, 3.0, (200, 7)), nodes[120] + 1e-9]:
        for size in (1, 37, 500):
            expected = int(np.argmin(((nodes[:size] - q) ** 2).sum(axis=1)))
            assert sphere_rrt._nearest(columns, size, q, dist) == expected
    assert sphere_rrt._nearest(columns, 500, nodes[120] + 1e-9, dist) == 120


def test_the_strict_covering_spheres_call_free_only_mesh_free_states(mbm_dir):
    """With no penetration allowed anywhere, a state the covering spheres call free is free
    on the meshes (the spheres hold them); the ends' own depths are allowed only where the
    model says so."""
    from rkhs_planner import plan
    from rkhs_planner.sphere_rrt import sphere_model

    problem = _problem(mbm_dir, "table_under_pick", 7)
    strict = sphere_model(problem, 0.0, allow_ends=False)
    checker = CollisionChecker(problem.robot, problem.scene)
    _, Q = plan(problem, refine=False).trajectory.sample(64)
    rng = np.random.default_rng(4)
    near = Q[rng.integers(0, len(Q), 300)] + rng.normal(0.0, 0.15, (300, Q.shape[1]))
    near = np.clip(near, problem.robot.lower, problem.robot.upper)
    free = [q for q in near if strict.state_free(q)]
    assert 30 < len(free) < len(near)  # both verdicts occur
    assert all(checker.state_is_free(q)[0] for q in free)
    tight = _problem(mbm_dir, "bookshelf_small", 9)  # its goal's spheres enter the shelf
    assert SphereModel(tight).state_free(tight.goal)
    assert not sphere_model(tight, 0.0, allow_ends=False).state_free(tight.goal)


def _on_polyline(p: np.ndarray, Q: np.ndarray) -> bool:
    """Whether p lies on the polyline through Q's rows (to 1e-9 rad)."""
    d = np.diff(Q, axis=0)
    s = np.clip(np.einsum("ij,ij->i", p - Q[:-1], d) / np.einsum("ij,ij->i", d, d), 0.0, 1.0)
    return bool(np.linalg.norm(Q[:-1] + s[:, None] * d - p, axis=1).min() < 1e-9)


def test_a_plans_shortcut_keeps_its_ends_and_is_shorter_and_deterministic(mbm_dir):
    """The refinement's shortcut of a detouring plan (`shortcut_path`): the same ends, a
    shorter path of fewer vertices, each edge one the
    relaxed spheres or the grown ones clear (a vertex shortcut or a corner cut) or a piece
    of the plan's own path, and the same path again for the same seed."""
    from rkhs_planner import plan
    from rkhs_planner.sphere_rrt import CUT_MARGIN, RELAXED_SHRINK, shortcut_path, sphere_model

    def length(W):
        return float(np.linalg.norm(np.diff(W, axis=0), axis=1).sum())

    problem = _problem(mbm_dir, "table_under_pick", 58)
    _, Q = plan(problem, refine=False).trajectory.sample(64)
    short = shortcut_path(problem, Q)
    assert np.array_equal(short[[0, -1]], Q[[0, -1]])
    assert len(short) < len(Q) / 2 and length(short) < 0.9 * length(Q)
    assert np.array_equal(short, shortcut_path(problem, Q))
    relaxed, grown = sphere_model(problem, RELAXED_SHRINK), sphere_model(problem, -CUT_MARGIN)
    for a, b in zip(short[:-1], short[1:], strict=True):
        piece = _on_polyline(0.5 * (a + b), Q) and _on_polyline(0.25 * a + 0.75 * b, Q)
        assert piece or relaxed.edge_free(a, b) or grown.edge_free(a, b)


def test_each_tree_starts_as_its_ends_retreat_chain(mbm_dir):
    """bookshelf_tall 44's goal sits deep in a shelf slot: the goal tree starts as the hand
    backed off along its approach axis, pose by pose, orientation held, and with that head
    start the covering spheres find a way within the last resorts' budget for them
    (without it, RNG seeds 1 to 3 found none within 10000 samples)."""
    from rkhs_planner.settings import RETREAT_CHAIN_STEP, RETREAT_CHAIN_TOL, SPHERE_SAMPLES

    problem = _problem(mbm_dir, "bookshelf_tall", 44)
    robot = problem.robot
    _, goal_chain = sphere_rrt.end_chains(problem)
    assert len(goal_chain) >= 3 and np.array_equal(goal_chain[0], problem.goal)
    M0 = robot.frame_pose(problem.goal, "panda_hand_tcp")
    for k, q in enumerate(goal_chain):
        M = M0.actInv(robot.frame_pose(q, "panda_hand_tcp"))  # in the goal hand's frame
        assert np.allclose(
            M.translation, [0.0, 0.0, -k * RETREAT_CHAIN_STEP], atol=RETREAT_CHAIN_TOL
        )
        assert np.abs(M.rotation - np.eye(3)).max() < RETREAT_CHAIN_TOL
    model = SphereModel(problem)
    clear = model.clear_prefix(goal_chain)
    assert len(clear) >= 2 and all(
        model.edge_free(a, b) for a, b in zip(clear[:-1], clear[1:], strict=True)
    )
    found = sphere_rrt_connect(problem, seed=1, max_samples=SPHERE_SAMPLES[0], model=model)
    assert found.found, found.message
    assert np.allclose(found.waypoints[-1], problem.goal)


def test_a_draw_stops_within_a_sample_of_its_deadline(mbm_dir):
    """table_under_pick 13's relaxed draw with RNG seed 4 finds nothing in 12000 samples
    (about 0.4 s). In one compiled chunk of all its samples, the clock is never read; the
    alarm (`sphere_rrt.alarm_at`) sets its halt flag at the deadline, 30 ms on, and the
    search stops within a sample of it."""
    import time

    from rkhs_planner.sphere_rrt import RELAXED_SHRINK, alarm_at, sphere_model

    problem = _problem(mbm_dir, "table_under_pick", 13)
    model = sphere_model(problem, RELAXED_SHRINK)
    sphere_rrt_connect(problem, 4, 32, model=model)  # the ends' retreat chains, solved once
    halt = np.zeros(1, dtype=np.bool_)
    deadline = time.perf_counter() + 0.03
    alarm_at(deadline, halt)
    found = sphere_rrt_connect(problem, 4, 12000, deadline, model, halt=halt, chunk=12000)
    assert not found.found and found.message == "time limit reached"
    assert found.samples == 12000  # one chunk, counted whole
    assert time.perf_counter() - deadline < 0.01
