"""The MotionBenchMaker sample as users run it: every file loads, bad requests are
rejected with the reason, and multi-start is deterministic."""

import numpy as np
import pytest

from rkhs_planner import PlanningInputError, load_problem
from rkhs_planner.multistart import (
    MultiStartOptions,
    plan_multistart,
    random_seeds,
    waypoint_seeds,
)
from rkhs_planner.optimizer import Planner

CLASSES = ("bookshelf_small", "bookshelf_tall", "box", "table_pick", "table_under_pick")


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
    assert loaded == 99
    assert rejected == [
        (
            "table_under_pick",
            "request0003",
            "goal is out of joint limits: panda_joint4 = -0.0428 not in [-3.0718, -0.0698]",
        )
    ]


@pytest.mark.parametrize("cls", ["bookshelf_small"])
def test_multistart_is_deterministic(mbm_dir, cls):
    scene, request = mbm_dir / cls / "scene0001.yaml", mbm_dir / cls / "request0001.yaml"
    problem = load_problem(scene, request, finger=0.065)
    ms = MultiStartOptions(time_budget=60.0, rng_seed=3)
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


def test_chomp_path_becomes_a_seed_in_the_planners_kernel():
    """The waypoint (CHOMP) optimization's verified path, refitted in the Gaussian kernel,
    starts and ends where the problem does; the multi-start then anchors it."""
    problem = load_problem()
    planner = Planner(problem)
    [(kind, seed)] = waypoint_seeds(planner)
    assert kind == "CHOMP path" and seed.kernel is planner.kernel
    ends = seed(np.array([0.0, 1.0]))
    assert np.allclose(ends, np.stack([problem.start, problem.goal]), atol=1e-6)
    result = planner.advance(planner.start(seed, anchored=True), 30)
    assert result.status == "success"


def test_cli_multistart_solves_an_mbm_problem_the_straight_line_does_not(mbm_dir, tmp_path, capsys):
    from rkhs_planner.cli import main

    cls = mbm_dir / "table_under_pick"
    files = ["--scene", str(cls / "scene0002.yaml"), "--request", str(cls / "request0002.yaml")]
    out = str(tmp_path / "t.json")
    assert main([*files, "--finger", "0.065", "--out", out]) == 1
    capsys.readouterr()
    assert main([*files, "--finger", "0.065", "--out", out, "--multistart"]) == 0
    text = capsys.readouterr().out
    assert "status: success" in text and "seed: " in text and "(1 tried)" not in text
