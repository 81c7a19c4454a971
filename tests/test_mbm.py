"""The MotionBenchMaker sample as users run it: every file loads, bad requests are
rejected with the reason, and multi-start is deterministic."""

import re

import numpy as np
import pytest

from rkhs_planner import PlanningInputError, load_problem
from rkhs_planner.multistart import (
    MultiStartOptions,
    approach_path_seeds,
    last_resort_seeds,
    plan_multistart,
    random_seeds,
    seed_order,
    seed_scores,
    waypoint_seeds,
)
from rkhs_planner.optimizer import Planner

CLASSES = (
    "bookshelf_small",
    "bookshelf_tall",
    "bookshelf_thin",
    "box",
    "cage",
    "table_pick",
    "table_under_pick",
)


def test_every_sample_file_loads_or_is_rejected_with_its_reason(mbm_dir):
    loaded, rejected = 0, []
    for cls in CLASSES:
        for request in sorted((mbm_dir / cls).glob("request*.yaml")):
            scene = mbm_dir / cls / request.name.replace("request", "scene")
            try:
                problem = load_problem(scene, request, finger=0.065)
            except PlanningInputError as exc:
                rejected.append((cls, request.stem, str(exc)))
                continue
            assert 7 <= len(problem.scene) <= 21
            loaded += 1
    assert loaded == 417
    why = "goal is out of joint limits: panda_joint4 = {} not in [-3.0718, -0.0698]"
    assert rejected == [
        ("table_pick", "request0031", why.format("-0.0680")),
        ("table_pick", "request0049", why.format("0.0166")),
        ("table_under_pick", "request0003", why.format("-0.0428")),
    ]


@pytest.mark.parametrize("cls", ["bookshelf_small"])
def test_multistart_is_deterministic(mbm_dir, cls):
    scene, request = mbm_dir / cls / "scene0001.yaml", mbm_dir / cls / "request0001.yaml"
    problem = load_problem(scene, request, finger=0.065)
    ms = MultiStartOptions(rng_seed=3)
    a, b = plan_multistart(problem, None, ms), plan_multistart(problem, None, ms)
    assert a.success and a.seeds_tried > 1  # the straight line alone does not solve it
    assert a.seeds_tried == b.seeds_tried and a.seed_kind == b.seed_kind
    assert np.array_equal(a.trajectory.coeffs, b.trajectory.coeffs)
    planner = Planner(problem)
    t = np.linspace(0, 1, 20)
    three = [s(t) for s in random_seeds(planner, ms)]
    assert all(
        np.array_equal(x, s(t)) for x, s in zip(three, random_seeds(planner, ms), strict=True)
    )
    four = random_seeds(planner, MultiStartOptions(rng_seed=4))
    assert not any(np.allclose(x, s(t)) for x, s in zip(three, four, strict=True))


def test_an_arm_under_the_table_is_planned_by_a_bold_run_first(mbm_dir):
    """Every seed of table_under_pick/request0015 starts deep in collision (the hopeless
    case): the bold large-step runs of the straight line go first and one passes, before
    any last resort is made; without them the plain multi-start does not solve it."""
    cls = mbm_dir / "table_under_pick"
    problem = load_problem(cls / "scene0015.yaml", cls / "request0015.yaml", finger=0.065)
    made = []

    def extra(planner):
        made.append(True)
        yield from ()

    result = plan_multistart(problem, None, MultiStartOptions(), extra_seeds=extra)
    assert result.success and result.seed_kind.startswith("straight (step ")
    assert not made  # the last resorts were never asked for
    plain = plan_multistart(problem, None, MultiStartOptions(bold_steps=(), iteration_budget=400))
    assert not plain.success


def test_a_shallow_contact_tries_the_last_resorts_before_the_bold_runs(mbm_dir):
    """bookshelf_tall/request0001's seeds start in shallow contact (not the hopeless case):
    the first round and the last resorts come before any bold run, which then gets its
    own phase; the plan is certified by the last resorts' approach path."""
    from rkhs_planner.multistart.schedule import Schedule

    cls = mbm_dir / "bookshelf_tall"
    problem = load_problem(cls / "scene0001.yaml", cls / "request0001.yaml", finger=0.065)
    asked = []

    def extra(planner):
        asked.append([label for label, _ in schedule.tried])
        yield from ()

    ms = MultiStartOptions(iteration_budget=200)
    schedule = Schedule(Planner(problem), ms, extra)
    assert not schedule.first_round()
    assert asked and len(asked[0]) == ms.last_resort_after
    labels = [label for label, _ in schedule.tried]
    assert not any(label.startswith("straight (step") for label in labels)
    schedule.bold_runs()
    bold = [label for label, _ in schedule.tried[len(labels) :]]
    assert bold and all(label.startswith("straight (step") for label in bold)
    result = plan_multistart(problem, extra_seeds=last_resort_seeds)
    assert result.success and result.seed_kind == "approach path"


@pytest.mark.parametrize(
    "changes", [{"bold_steps": (0.0,)}, {"bold_steps": (-1.0, 1.0)}, {"bold_quantum": 0}]
)
def test_impossible_bold_settings_are_refused(changes):
    with pytest.raises(PlanningInputError, match="impossible multi-start settings"):
        MultiStartOptions(**changes)


def test_a_stalled_first_quantum_yields_its_rest_and_stays_alive(mbm_dir):
    """table_pick/request0027's straight line hovers at its seed's obstacle cost: its
    first quantum stops after `stall_after` iterations, not `quantum`, and the run stays
    alive for the later rounds; with the stall test off it gets the whole quantum."""
    from rkhs_planner.multistart.schedule import Schedule

    cls = mbm_dir / "table_pick"
    problem = load_problem(cls / "scene0027.yaml", cls / "request0027.yaml", finger=0.065)
    runs = {}
    for stall_after in (MultiStartOptions().stall_after, 0):
        ms = MultiStartOptions(stall_after=stall_after)
        schedule = Schedule(Planner(problem), ms, None)
        assert not schedule.attempt_seed(0, ms.quantum)
        runs[stall_after] = run = schedule.runs[0]
        assert run.status == "running" and run.nit < ms.run_iterations
    stalled, full = runs[MultiStartOptions().stall_after], runs[0]
    assert stalled.nit == MultiStartOptions().stall_after
    costs = stalled.history["obstacle"]
    assert min(costs) > MultiStartOptions().stall_ratio * costs[0]
    assert full.nit == MultiStartOptions().quantum


def test_the_later_rounds_go_on_with_every_drawn_way_beside_the_cheapest_own_runs(mbm_dir):
    """bookshelf_tall/request0002, whose seeds do not clear in a few iterations: in a later
    round every live run of a path drawn on smaller spheres (`Run.grazes`, its obstacle
    cost up by design; here two via-point seeds marked so) gets iterations, whatever its
    cost, and of the other runs only the `keep` of lowest cost (one here)."""
    from rkhs_planner.multistart.schedule import Schedule
    from rkhs_planner.settings import RELAXED_SHRINK

    cls = mbm_dir / "bookshelf_tall"
    problem = load_problem(cls / "scene0002.yaml", cls / "request0002.yaml", finger=0.065)
    ms = MultiStartOptions(keep=1)
    schedule = Schedule(Planner(problem), ms, None)
    for k in range(1, 5):
        assert not schedule.attempt_seed(k, 1)
    planner = schedule.planner
    drawn = [planner.start(schedule.own[k], anchored=True, grazes=RELAXED_SHRINK) for k in (5, 6)]
    for n, run in enumerate(drawn):
        assert not schedule.attempt(f"drawn #{n}", run, 1)
    runs = [run for _, run in schedule.tried]
    assert all(run.status == "running" for run in runs)
    own = [run for run in runs if not run.grazes]
    cheapest = min(own, key=lambda r: r.obstacle)
    before = {id(run): run.nit for run in runs}
    schedule.options = MultiStartOptions(
        keep=1, iteration_budget=schedule.used + 3 * 2 * ms.quantum
    )
    schedule.later_rounds()
    moved = {id(run) for run in runs if run.nit > before[id(run)]}
    assert moved == {id(run) for run in drawn} | {id(cheapest)}


def test_a_drawn_way_a_few_iterations_short_is_certified_in_the_later_rounds(
    mbm_dir, tmp_path, cross_problems
):
    """bookshelf_tall/request0002 in its scene moved by (16, -19, -8) mm (a problem nobody
    had planned): the relaxed sphere sampler finds ways in, none certified within its
    first quantum, and the own runs stuck in local minima cost less. Continued in the
    later rounds, a drawn way is certified there; ranked with the own runs by cost, none
    was, and the plan failed after every last resort (5 s)."""
    cls = mbm_dir / "bookshelf_tall"
    scene = tmp_path / "scene0002.yaml"
    offset = np.array([0.0162, -0.0193, -0.0079])
    scene.write_text(cross_problems.moved_scene(cls / "scene0002.yaml", offset))
    problem = load_problem(scene, cls / "request0002.yaml", finger=0.065)
    result = plan_multistart(problem, extra_seeds=last_resort_seeds)
    assert result.success, result.message
    assert result.seed_kind == "sphere RRT path (relaxed)" and "later rounds" in result.phases
    assert "final last resorts" not in result.phases


@pytest.mark.parametrize("changes", [{"stall_after": -1}, {"stall_ratio": 1.5}])
def test_impossible_stall_settings_are_refused(changes):
    with pytest.raises(PlanningInputError, match="impossible multi-start settings"):
        MultiStartOptions(**changes)


def test_background_draws_give_the_same_plan(mbm_dir):
    """cage/request0009 is won by a relaxed sphere path: drawn ahead in background threads
    (`background_draws`) the draws are the same paths, so the plan is the same to the
    bit."""
    cls = mbm_dir / "cage"
    problem = load_problem(cls / "scene0009.yaml", cls / "request0009.yaml", finger=0.065)
    plans = [
        plan_multistart(problem, None, MultiStartOptions(background_draws=b), last_resort_seeds)
        for b in (False, True)
    ]
    assert all(p.success for p in plans)
    assert plans[0].seed_kind == plans[1].seed_kind == "sphere RRT path (relaxed)"
    assert np.array_equal(plans[0].trajectory.times, plans[1].trajectory.times)
    assert np.array_equal(plans[0].trajectory.coeffs, plans[1].trajectory.coeffs)


def test_the_next_draw_started_ahead_gives_the_same_plan(mbm_dir, monkeypatch):
    """cage/request0009's relaxed draw starts in the background while the covering one is
    drawn (`settings.SPHERE_PREFETCH`): the plan is the one drawn one draw at a time, to
    the bit."""
    from rkhs_planner import sphere_rrt

    cls = mbm_dir / "cage"
    problem = load_problem(cls / "scene0009.yaml", cls / "request0009.yaml", finger=0.065)
    ahead = plan_multistart(problem, extra_seeds=last_resort_seeds)
    assert sphere_rrt.SPHERE_PREFETCH >= 1
    monkeypatch.setattr(sphere_rrt, "SPHERE_PREFETCH", 0)
    plans = [plan_multistart(problem, extra_seeds=last_resort_seeds), ahead]
    assert all(p.success and p.seed_kind == "sphere RRT path (relaxed)" for p in plans)
    assert np.array_equal(plans[0].trajectory.times, plans[1].trajectory.times)
    assert np.array_equal(plans[0].trajectory.coeffs, plans[1].trajectory.coeffs)


def test_a_draw_started_ahead_stops_with_the_seeds_that_started_it(mbm_dir):
    """table_under_pick/request0013: the first sphere draw (covering spheres, RNG seed 2)
    finds a way while the next, started ahead (relaxed, RNG seed 4: none in its 12000
    samples, about 0.4 s), runs on; closing the seeds halts it within a sample, so no draw
    outlives the plan that started it."""
    import threading
    import time

    from rkhs_planner.multistart import sphere_path_seeds
    from rkhs_planner.multistart.last_resorts import _RELAXED
    from rkhs_planner.optimizer import Planner

    def drawing() -> bool:
        return any(t.name.startswith("sphere-draws") for t in threading.enumerate())

    cls = mbm_dir / "table_under_pick"
    problem = load_problem(cls / "scene0013.yaml", cls / "request0013.yaml", finger=0.065)
    seeds = sphere_path_seeds(Planner(problem), [(2, 0.0, 768), (4, *_RELAXED[1:])])
    kind, _, grazes = next(seeds)
    assert kind == "sphere RRT path" and grazes == 0.0 and drawing()
    seeds.close()
    stop = time.perf_counter() + 0.2
    while drawing() and time.perf_counter() < stop:
        time.sleep(0.005)
    assert not drawing()


def test_closed_background_draws_halt_within_a_sample(mbm_dir):
    """table_under_pick/request0013's relaxed draw with RNG seed 4 finds no way in its
    12000 samples: closed right after it starts in the background, it stops long before
    them."""
    from rkhs_planner.multistart.last_resorts import _RELAXED
    from rkhs_planner.sphere_rrt import SphereDraws

    cls = mbm_dir / "table_under_pick"
    problem = load_problem(cls / "scene0013.yaml", cls / "request0013.yaml", finger=0.065)
    attempt = (4, *_RELAXED[1:])
    full = SphereDraws(problem, [attempt])[0]
    assert not full.found and full.samples == attempt[2]
    draws = SphereDraws(problem, [attempt])
    draws.start()
    draws.close()
    halted = draws[0]
    assert not halted.found and halted.message == "halted"
    assert halted.samples < attempt[2]


def test_a_found_path_clear_as_it_is_wins_before_its_first_step(mbm_dir):
    """bookshelf_tall/request0060 (once the sample's slowest plan, seconds through OMPL's
    RRT-Connect): the sphere sampler's path, refitted, already passes the meshes and the
    certificate, so it is the plan as it is, without an optimizer step."""
    cls = mbm_dir / "bookshelf_tall"
    problem = load_problem(cls / "scene0060.yaml", cls / "request0060.yaml", finger=0.065)
    result = plan_multistart(problem, extra_seeds=last_resort_seeds)
    assert result.success and result.seed_kind.startswith("sphere RRT path")
    assert result.nit == 0 and result.validation.ok


def test_chomp_path_becomes_a_seed_in_the_planners_kernel(mbm_dir):
    """The waypoint (CHOMP) optimization's verified path, shortened and as it is, refitted
    in the Gaussian kernel: both start and end where the problem does, the shortened one
    is shorter, and the multi-start anchored on it passes (table_under_pick/request0014:
    CHOMP's way out from under the table keeps a detour of about 2 rad)."""
    cls = mbm_dir / "table_under_pick"
    problem = load_problem(cls / "scene0014.yaml", cls / "request0014.yaml", finger=0.065)
    planner = Planner(problem)
    (kind, short), (kind_full, full) = waypoint_seeds(planner)
    assert (kind, kind_full) == ("CHOMP path (shortened)", "CHOMP path")
    t = np.linspace(0.0, 1.0, 500)
    for seed in (short, full):
        assert seed.kernel is planner.kernel
        ends = seed(np.array([0.0, 1.0]))
        assert np.allclose(ends, np.stack([problem.start, problem.goal]), atol=1e-6)
    length = [np.linalg.norm(np.diff(s(t), axis=0), axis=1).sum() for s in (short, full)]
    assert length[0] < 0.8 * length[1]
    run = planner.advance(planner.start(short, anchored=True), 30)
    assert run.status == "success"
    (_, again), _ = waypoint_seeds(planner)  # the shortening is seeded: same seed again
    assert np.array_equal(again.coeffs, short.coeffs)


def test_cli_default_solves_an_mbm_problem_the_single_run_does_not(mbm_dir, tmp_path, capsys):
    """The request's fingers (0.065) are taken without --finger; the default multi-start
    plans what the paper's single run (--single) does not."""
    from rkhs_planner.cli import main

    cls = mbm_dir / "table_under_pick"
    files = ["--scene", str(cls / "scene0002.yaml"), "--request", str(cls / "request0002.yaml")]
    out = str(tmp_path / "t.json")
    assert main([*files, "--out", out, "--single"]) == 1
    assert "planning failed" in capsys.readouterr().err
    assert main([*files, "--out", out]) == 0
    text = capsys.readouterr().out
    seed = next(line for line in text.splitlines() if line.startswith("seed: "))
    assert "status: success" in text
    assert not re.fullmatch(r"seed: straight \(\d+ tried\)", seed), seed  # not the plain line


def test_cli_multistart_settings(mbm_dir, tmp_path, capsys):
    from rkhs_planner.cli import main

    cls = mbm_dir / "table_under_pick"
    files = ["--scene", str(cls / "scene0015.yaml"), "--request", str(cls / "request0015.yaml")]
    common = [*files, "--out", str(tmp_path / "t.json")]
    ms = ["--seeds", "6", "--time-limit", "30", "--rng-seed", "2"]
    assert main([*common, *ms]) == 0
    assert "status: success" in capsys.readouterr().out
    assert main([*common, "--seeds", "6", "--single"]) == 2
    assert "--seeds only apply to the multi-start" in capsys.readouterr().err
    assert main([*common, "--seeds", "-1"]) == 2
    assert "--seeds must be at least 0, got -1" in capsys.readouterr().err
    assert main([*common, "--rng-seed", "-1"]) == 2
    assert "--rng-seed must be at least 0, got -1" in capsys.readouterr().err
    assert main([*common, "--time-limit", "0"]) == 2
    assert "--time-limit must be positive, got 0" in capsys.readouterr().err


def test_seed_order_scores_lazily_but_orders_as_if_all_were_scored(mbm_dir):
    cls = mbm_dir / "box"
    problem = load_problem(cls / "scene0003.yaml", cls / "request0003.yaml", finger=0.065)
    planner = Planner(problem)
    ms = MultiStartOptions(score_batch=5)
    seeds = [planner.straight(), *random_seeds(planner, ms)]
    t = np.linspace(0.0, 1.0, ms.score_samples)
    length = np.array([np.linalg.norm(np.diff(s(t), axis=0), axis=1).sum() for s in seeds])
    excess = length / np.linalg.norm(problem.goal - problem.start) - 1.0
    Q = np.stack([s(t) for s in seeds])
    key = seed_scores(planner, Q) + ms.length_weight * np.maximum(excess, 0.0)
    order, keys = map(list, zip(*seed_order(planner, seeds, ms), strict=True))
    assert sorted(order) == list(range(len(seeds)))
    assert np.allclose(keys, key[order])
    assert np.all(np.diff(key[order]) >= -1e-12)  # by key, lowest first
    assert key[order[0]] < key[0]  # here a bent seed beats the straight line


def test_a_clear_line_leads_the_order_before_the_other_seeds_are_made(mbm_dir):
    """bookshelf_small/request0042's straight line is clear on the score grid: the
    multi-start tries it without making the via-point seeds, and the whole order is the
    one every seed's score gives, the line's key included (the bold runs are not in it:
    they come after the last resorts)."""
    from rkhs_planner.multistart.schedule import Schedule

    cls = mbm_dir / "bookshelf_small"
    problem = load_problem(cls / "scene0042.yaml", cls / "request0042.yaml", finger=0.065)
    ms = MultiStartOptions()
    schedule = Schedule(Planner(problem), ms, None)
    order = schedule.order()
    head = [next(order)]
    assert "own" not in vars(schedule)  # no via-point seed made yet
    assert [k for k, _ in head] == [0]
    full = list(seed_order(schedule.planner, schedule.own, ms))
    assert head + list(order) == full
    assert not set(schedule.bolds) & {k for k, _ in full}
    result = plan_multistart(problem)
    assert result.success and result.seed_kind == "straight"


def test_a_relaxed_sphere_path_is_judged_by_the_meshes_within_its_shrink(mbm_dir):
    """bookshelf_tall/request0002 with its goal as a pose (a tight grasp): the relaxed
    sphere sampler finds ways in, whose covering spheres penetrate by up to its shrink.
    Judged by the meshes once within the slack plus that shrink, one is certified without
    the exact-mesh RRT-Connect; held to the slack alone, none ever reached the mesh check
    and the plan failed. A seed's depth must be a depth."""
    from rkhs_planner.benchmark import as_pose_goal

    cls = mbm_dir / "bookshelf_tall"
    problem = load_problem(cls / "scene0002.yaml", cls / "request0002.yaml", finger=0.065)
    pose, _ = as_pose_goal(problem, goal_set=False)
    result = plan_multistart(pose, extra_seeds=lambda p: last_resort_seeds(p, rrt_states=0))
    assert result.success and result.seed_kind == "sphere RRT path (relaxed)"
    assert pose.goal_reached(result.trajectory.goal)
    for depth in (-0.01, float("nan")):
        with pytest.raises(PlanningInputError, match="impossible grazes"):
            Planner(pose).start(grazes=depth)


def test_tight_shelf_goal_is_entered_through_its_backed_off_pose(mbm_dir):
    """bookshelf_small/request0006: no via-point seed and no CHOMP run reaches this grasp;
    planning to the pose 6 cm back along the hand's axis and joining the straight approach
    does, and the optimizer passes the joined path at once."""
    cls = mbm_dir / "bookshelf_small"
    problem = load_problem(cls / "scene0006.yaml", cls / "request0006.yaml", finger=0.065)
    planner = Planner(problem)
    start, goal = planner.workspace.end_clearance
    assert start > goal + 0.05  # the goal is the tight end
    kind, seed = next(approach_path_seeds(planner))
    run = planner.advance(planner.start(seed, anchored=True), 15)
    assert kind == "approach path" and run.status == "success"
    pre = problem.robot.retreat(problem.goal, 0.06)
    _, q = seed.sample(400)
    # it does pass the backed-off pose, within what its refit through N_VIA via points
    # (0.09 of the path apart) gives or takes
    assert np.abs(q - pre).max(axis=1).min() < 0.06


def test_a_backed_off_pose_the_own_seeds_miss_is_reached_through_the_sphere_sampler(
    mbm_dir, monkeypatch
):
    """bookshelf_small/request0052: no own seed of the plan to the backed-off pose reaches
    it; that plan's own last resort, the covering sphere sampler, does, and the approach
    path through it solves the problem (before, the approach was given up after its whole
    iteration budget)."""
    from rkhs_planner.multistart import last_resorts

    cls = mbm_dir / "bookshelf_small"
    problem = load_problem(cls / "scene0052.yaml", cls / "request0052.yaml", finger=0.065)
    plans = []
    original = last_resorts.plan_multistart

    def recorded(*args, **kwargs):
        plans.append(original(*args, **kwargs))
        return plans[-1]

    monkeypatch.setattr(last_resorts, "plan_multistart", recorded)
    result = plan_multistart(problem, extra_seeds=last_resort_seeds)
    assert result.success and result.seed_kind == "approach path"
    assert [p.seed_kind for p in plans] == ["sphere RRT path"] and plans[0].success


DEFAULT_CASES = [  # two problems of every class, a few tens of ms each
    ("bookshelf_small", 3), ("bookshelf_small", 4), ("bookshelf_tall", 3), ("bookshelf_tall", 6),
    ("bookshelf_thin", 1), ("bookshelf_thin", 2), ("box", 1), ("box", 2), ("cage", 4),
    ("cage", 5), ("table_pick", 1), ("table_pick", 6), ("table_under_pick", 2),
    ("table_under_pick", 5),
]  # fmt: skip


@pytest.mark.parametrize("cls, number", DEFAULT_CASES)
def test_the_default_plan_solves_problems_of_every_class(mbm_dir, cls, number):
    """plan(problem) as a user calls it, the fingers from the request: certified."""
    from rkhs_planner import plan

    folder = mbm_dir / cls
    problem = load_problem(folder / f"scene{number:04d}.yaml", folder / f"request{number:04d}.yaml")
    assert problem.robot.finger == 0.065
    result = plan(problem)
    assert result.success, result.message
    assert result.certified_clearance > 0


@pytest.mark.parametrize("cls", sorted({c for c, _ in DEFAULT_CASES}))
def test_plain_rkhs_plan_solves_a_problem_of_every_class(mbm_dir, tmp_path, capsys, cls):
    from rkhs_planner.cli import main

    number = next(n for c, n in DEFAULT_CASES if c == cls)
    folder = mbm_dir / cls
    files = ["--scene", str(folder / f"scene{number:04d}.yaml")]
    files += ["--request", str(folder / f"request{number:04d}.yaml")]
    assert main([*files, "--out", str(tmp_path / "t.json"), "--quiet"]) == 0
    assert "status: success" in capsys.readouterr().out


def test_a_problem_every_first_draw_fails_is_solved_by_a_fresh_draw_of_the_sampler(mbm_dir):
    """bookshelf_tall/request0002: the own seeds and the sampler's covering and first
    relaxed draws fail; a fresh draw of the relaxed sampler finds a way that the kernel
    refits and certifies, before the later rounds and RRT-Connect's seconds."""
    from rkhs_planner import plan

    folder = mbm_dir / "bookshelf_tall"
    problem = load_problem(folder / "scene0002.yaml", folder / "request0002.yaml")
    result = plan(problem)
    assert result.success, result.message
    assert result.seed_kind == "sphere RRT path (relaxed)"
    assert result.certified_clearance > 0
