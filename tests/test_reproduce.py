"""rkhs_planner.experiments: every experiment runs in a tiny form and writes its figure,
its table (our numbers beside the paper's) and its raw numbers."""

from __future__ import annotations

import json

import pytest

from rkhs_planner.experiments import EXPERIMENTS, RUNNERS, Scale, reproduce
from rkhs_planner.experiments.kernels import kernel_options
from rkhs_planner.experiments.measure import arm_problem, equal_progress, measure
from rkhs_planner.experiments.tables import NOTES_BEGIN, NOTES_END

HEADER = "| Quantity | Paper | Ours | Agrees | Explanation |"


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    scale = Scale.tiny()
    return out, {name: RUNNERS[name](out, scale, 0) for name in EXPERIMENTS}


def _rows(md: str) -> list[list[str]]:
    lines = [line for line in md.splitlines() if line.startswith("| ")]
    assert lines[0] == HEADER
    return [[c.strip() for c in line.strip("|").split("|")] for line in lines[1:]]


@pytest.mark.parametrize("name", ["kernels", "large_steps", "max_vs_integral", "countertop"])
def test_experiment_writes_figure_table_and_numbers(outputs, name):
    out, md = outputs
    assert (out / f"{name}.md").read_text() == md[name]
    rows = _rows(md[name])
    assert rows and all(len(r) == 5 for r in rows)
    assert {r[3] for r in rows} <= {"agrees", "disagrees", "—"}
    assert any(r[3] in ("agrees", "disagrees") for r in rows)
    for r in rows:  # a disagreement always comes with a reason
        assert r[3] != "disagrees" or r[4]
    assert (out / f"{name}.png").stat().st_size > 10_000
    json.loads((out / f"{name}.json").read_text())
    assert str(out) not in md[name]  # no absolute output paths in what gets committed


def test_kernels_table_has_the_paper_tests_at_equal_lambda_and_equal_progress(outputs):
    out, md = outputs
    rows = _rows(md["kernels"])
    assert rows[0][1].startswith("t(99) = −2.63") and rows[1][1].startswith("t(99) = −3.53")
    assert rows[0][2].startswith("t(2) = ")  # 3 tiny scenes: 2 degrees of freedom
    assert rows[0][0].endswith("equal lambda")
    assert any(r[0].endswith("equal progress") and r[1] == rows[0][1] for r in rows)
    assert any("Laplacian RBF (width 1)" in r[0] for r in rows)
    data = json.loads((out / "kernels.json").read_text())
    kernels = {"gaussian", "laplacian", "laplacian_wide", "bspline", "waypoints"}
    assert set(data["obstacle"]) == set(data["equal_progress"]["obstacle"]) == kernels
    assert len(data["obstacle"]["gaussian"]) == 3
    assert len(data["obstacle"]["gaussian"][0]) == Scale.tiny().kernel_iterations + 1
    assert data["equal_progress"]["max_reach_error"] < 1e-6


def test_run_records_the_straight_line_then_every_iteration():
    problem = arm_problem(1)
    options = kernel_options("gaussian", Scale.tiny())
    r = measure(problem, options, keep=(0, 3))
    assert len(r.obstacle) == len(r.smoothness) == 4
    assert r.smoothness[0] < 1e-9 and r.obstacle[-1] < r.obstacle[0]
    assert set(r.snapshots) == {0, 3} and r.snapshots[3].shape == (100, 3)
    assert r.first_move > 0


def test_equal_progress_matches_the_first_step_to_the_gaussians():
    """Scaling lambda and beta by the reach ratio makes the waypoint kernel's first step
    move the trajectory exactly as far as the Gaussian's."""
    problem = arm_problem(1)
    scale = Scale.tiny()
    gaussian = measure(problem, kernel_options("gaussian", scale), record=False)
    waypoints = measure(problem, kernel_options("waypoints", scale), record=False)
    ratio = waypoints.first_move / gaussian.first_move
    assert 0.05 < ratio < 0.5  # the waypoint kernel's step is the shorter
    scaled = equal_progress(kernel_options("waypoints", scale), ratio)
    assert scaled.beta / scaled.step == pytest.approx(0.5 / 8.0)
    again = measure(problem, scaled, record=False)
    assert again.first_move == pytest.approx(gaussian.first_move, rel=1e-9)


def test_reproduce_writes_the_index_and_keeps_the_notes(tmp_path, capsys):
    notes = f"{NOTES_BEGIN}\nWhy the numbers moved.\n{NOTES_END}"
    (tmp_path / "README.md").write_text(f"# old\n\n{notes}\n\nold tables\n")
    command = "python scripts/reproduce_paper.py --experiment countertop --seed 4"
    reproduce(["countertop"], tmp_path, Scale.tiny(), 4, command)
    index = (tmp_path / "README.md").read_text()
    assert f"`{command}`" in index and HEADER in index
    assert notes in index and "old tables" not in index
    assert "countertop: " in capsys.readouterr().err
