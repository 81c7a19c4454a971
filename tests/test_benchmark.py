"""The benchmark sweep: records, summary, plot, and the same records wherever it runs."""

import csv
from dataclasses import asdict
from pathlib import Path

import pytest

from rkhs_planner.benchmark import OVERVIEW_COLUMNS, SUMMARY_COLUMNS, find_problems, run
from rkhs_planner.problem import SCENES_DIR
from rkhs_planner.sweep import main as sweep

COUNTER = SCENES_DIR / "countertop"
TIMING_FIELDS = {"planning_time_s", "refine_time_s", "report_time_s", "timing_time_s"}


def test_benchmark_command_with_all_three_planners(tmp_path, capsys):
    out = tmp_path / "bench"
    code = sweep(
        [str(COUNTER), "--limit", "2", "--finger", "0.04", "--out", str(out), "--rrt-time", "1"]
    )
    assert code == 0
    rows = list(csv.DictReader((out / "records.csv").open()))
    assert len(rows) == 6
    assert {r["planner"] for r in rows} == {"rkhs", "chomp", "rrtconnect"}
    for r in rows:
        assert r["status"] in ("success", "failed", "rejected")
        if r["status"] == "success":
            assert float(r["motion_time_s"]) > 0
            assert (
                max(float(r[k]) for k in ("peak_velocity", "peak_acceleration", "peak_jerk"))
                <= 1 + 1e-4  # the timing module holds limits to 1e-4 relative
            )
    rkhs = [r for r in rows if r["planner"] == "rkhs"]
    assert all(r["status"] == "success" for r in rkhs)
    lines = (out / "summary.md").read_text().splitlines()
    assert all(c in lines[0] for c in OVERVIEW_COLUMNS)  # the groups of classes first
    assert any(all(c in line for c in SUMMARY_COLUMNS) for line in lines)  # then per class
    assert (out / "times.png").stat().st_size > 1000


def test_rejected_requests_are_records_with_reasons(tmp_path):
    bad = tmp_path / "cls"
    bad.mkdir()
    (bad / "scene.yaml").write_text((COUNTER / "scene.yaml").read_text())
    text = (COUNTER / "request01.yaml").read_text().replace("panda_joint1", "elbow", 1)
    (bad / "request0001.yaml").write_text(text)
    (record,) = run(
        [(t[0], str(t[1]), str(t[2]), "rkhs", 0.04, {}) for t in find_problems([bad])], bar=False
    )
    assert record.status == "rejected" and "unknown joint name" in record.reason


def test_dask_local_cluster_gives_the_same_records_as_local_workers():
    import distributed

    tasks = [
        (k, str(s), str(r), "rkhs", 0.04, {"rrt_time": 0.0})
        for k, s, r in find_problems([COUNTER])[:2]
    ]
    local = run(tasks, workers=2, bar=False)
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        remote = run(tasks, scheduler=cluster.scheduler_address, bar=False)

    def strip(records):
        return [{k: v for k, v in asdict(r).items() if k not in TIMING_FIELDS} for r in records]

    assert strip(local) == strip(remote)


def _two_classes(mbm_dir: Path, tmp_path: Path) -> Path:
    """A folder holding two classes of the sample (box, cage), linked: fewer files to write."""
    sample = tmp_path / "sample"
    for klass in ("box", "cage"):
        (sample / klass).mkdir(parents=True)
        for f in (mbm_dir / klass).glob("*.yaml"):
            (sample / klass / f.name).symlink_to(f)
    return sample


def test_reversed_problems_swap_each_start_and_goal(mbm_dir, tmp_path, cross_problems):
    """`make_cross_problems.py --shift 0 --reverse`: each problem's goal becomes its start
    and its start (the home pose) its goal, in the same scene."""
    import numpy as np

    from rkhs_planner import load_problem

    assert cross_problems.main([str(mbm_dir), str(tmp_path), "--shift", "0", "--reverse"]) == 0
    for klass, n in (("box", 1), ("cage", 33)):
        original, swapped = (
            load_problem(root / klass / f"scene{n:04d}.yaml", root / klass / f"request{n:04d}.yaml")
            for root in (mbm_dir, tmp_path)
        )
        np.testing.assert_array_equal(swapped.start, original.goal)
        np.testing.assert_array_equal(swapped.goal, original.start)


def test_moved_scenes_keep_each_problem_and_move_its_objects_together(
    mbm_dir, tmp_path, cross_problems
):
    """`make_cross_problems.py --shift 0 --jitter 0.01`: the same start and goal, every
    object of a scene moved by one offset of at most 1 cm along each axis, a new offset for
    each scene; the same seed writes the same scenes."""
    import numpy as np

    from rkhs_planner import load_problem

    sample = _two_classes(mbm_dir, tmp_path)
    out = [tmp_path / "a", tmp_path / "b"]
    for folder in out:
        args = (str(sample), str(folder), "--shift", "0", "--jitter", "0.01", "--seed", "3")
        assert cross_problems.main(list(args)) == 0
    offsets = []
    for klass, n in (("box", 1), ("cage", 33), ("cage", 34)):
        name = f"{klass}/scene{n:04d}.yaml"
        assert (out[0] / name).read_text() == (out[1] / name).read_text()
        original, moved = (
            load_problem(root / name, root / f"{klass}/request{n:04d}.yaml")
            for root in (mbm_dir, out[0])
        )
        np.testing.assert_array_equal(moved.start, original.start)
        np.testing.assert_array_equal(moved.goal, original.goal)
        pairs = zip(original.scene.objects, moved.scene.objects, strict=True)
        shift = np.array([b.translation - a.translation for a, b in pairs])
        np.testing.assert_allclose(shift, np.broadcast_to(shift[0], shift.shape), atol=1e-12)
        assert 0.0 < np.abs(shift[0]).max() <= 0.01
        offsets.append(shift[0])
    assert not np.allclose(offsets[1], offsets[2])
    with pytest.raises(SystemExit):
        cross_problems.main([str(sample), str(tmp_path / "c"), "--shift", "0", "--jitter", "-1"])


def test_turned_scenes_move_as_one_rigid_body(mbm_dir, tmp_path, cross_problems):
    """`make_cross_problems.py --shift 0 --turn 3`: each scene turned about the vertical by
    one yaw of at most 3 degrees, every object alike (their gaps to each other and their
    heights kept), a different yaw for each scene; the start and goal unchanged."""
    import numpy as np

    from rkhs_planner import load_problem

    sample = _two_classes(mbm_dir, tmp_path)
    args = (str(sample), str(tmp_path / "out"), "--shift", "0", "--turn", "3", "--seed", "1")
    assert cross_problems.main(list(args)) == 0
    yaws = []
    for klass, n in (("box", 2), ("cage", 5), ("cage", 6)):
        original, turned = (
            load_problem(root / f"{klass}/scene{n:04d}.yaml", root / f"{klass}/request{n:04d}.yaml")
            for root in (mbm_dir, tmp_path / "out")
        )
        np.testing.assert_array_equal(turned.start, original.start)
        np.testing.assert_array_equal(turned.goal, original.goal)
        before = [(o.rotation, o.translation) for o in original.scene.objects]
        after = [(o.rotation, o.translation) for o in turned.scene.objects]
        turns = [Ra @ Rb.T for (Rb, _), (Ra, _) in zip(before, after, strict=True)]
        np.testing.assert_allclose(turns, np.broadcast_to(turns[0], (len(turns), 3, 3)), atol=1e-9)
        yaw = np.arctan2(turns[0][1, 0], turns[0][0, 0])
        np.testing.assert_allclose(turns[0][2], (0, 0, 1), atol=1e-12)
        assert 0.0 < abs(yaw) <= np.radians(3.0)
        p0, p1 = np.array([t for _, t in before]), np.array([t for _, t in after])
        np.testing.assert_allclose(p1 - p1[0], (p0 - p0[0]) @ turns[0].T, atol=1e-9)
        np.testing.assert_allclose(p1[:, 2], p0[:, 2], atol=1e-12)
        yaws.append(yaw)
    assert not np.isclose(yaws[1], yaws[2])
    with pytest.raises(SystemExit):
        cross_problems.main([str(sample), str(tmp_path / "c"), "--shift", "0", "--turn", "nan"])
