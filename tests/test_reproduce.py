"""scripts/reproduce_paper.py: every experiment runs in a tiny form and writes its figure,
its table (our numbers beside the paper's) and its raw numbers."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parent.parent / "scripts" / "reproduce_paper.py"
HEADER = "| Quantity | Paper | Ours | Agrees | Explanation |"


def _load():
    spec = importlib.util.spec_from_file_location("reproduce_paper", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules.setdefault("reproduce_paper", module)
    spec.loader.exec_module(module)
    return module


reproduce = _load()


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    scale = reproduce.Scale.tiny()
    return out, {name: reproduce.RUNNERS[name](out, scale, 0) for name in reproduce.EXPERIMENTS}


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


def test_kernels_table_has_the_paper_tests(outputs):
    out, md = outputs
    rows = _rows(md["kernels"])
    assert rows[0][1].startswith("t(99) = −2.63") and rows[1][1].startswith("t(99) = −3.53")
    assert rows[0][2].startswith("t(2) = ")  # 3 tiny scenes: 2 degrees of freedom
    data = json.loads((out / "kernels.json").read_text())
    assert set(data["obstacle"]) == {"gaussian", "laplacian", "bspline", "waypoints"}
    assert len(data["obstacle"]["gaussian"]) == 3
    assert len(data["obstacle"]["gaussian"][0]) == reproduce.Scale.tiny().kernel_iterations + 1


def test_run_records_the_straight_line_then_every_iteration():
    problem = reproduce.arm_problem(1)
    options = reproduce.kernel_options("gaussian", reproduce.Scale.tiny())
    r = reproduce.run(problem, options, keep=(0, 3))
    assert len(r.obstacle) == len(r.smoothness) == 4
    assert r.smoothness[0] < 1e-9 and r.obstacle[-1] < r.obstacle[0]
    assert set(r.snapshots) == {0, 3} and r.snapshots[3].shape == (100, 3)


def test_main_writes_the_index(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(reproduce.Scale, "quick", classmethod(lambda cls: cls.tiny()))
    argv = ["--experiment", "kernels", "--quick", "--out", str(tmp_path), "--seed", "4"]
    assert reproduce.main(argv) == 0
    index = (tmp_path / "README.md").read_text()
    assert "--experiment kernels --quick --seed 4" in index and HEADER in index
    assert "random_scene(4)" in capsys.readouterr().err
