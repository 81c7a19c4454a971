"""docs/paper/ matches the code: the full reproduction, rerun into a temporary directory
with the committed command, gives every committed number again. The JSON files hold no
timings; floats are compared within a relative 2e-5 (they are written to 6 significant
digits), everything else exactly, except the runs that differ from machine to machine
(`machine_dependent`): the waypoint kernel's runs of CHOMP on the counter-top and in the
maze amplify the last bits in which numpy's and OpenBLAS's kernels, chosen by processor,
round apart (on two machines of the same kind, with the same code, CHOMP's smoothness after 10
iterations is 894.24 on one and 881.10 on the other; the waypoints at lambda = 4 clear the
maze after 149 iterations on one and not within 200 on the other), and any maze run of the
step sweep longer than LONG_RUN iterations, whose fixed steps accumulate those bits (the
Gaussian at lambda = 3 clears the maze after 171 iterations on an AMD EPYC machine of the
same kind and not within 200 on the one that committed the numbers). Those are compared in
their keys only."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

from rkhs_planner.experiments import EXPERIMENTS

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs" / "paper"
REGENERATE = "python scripts/reproduce_paper.py"
REL_TOL, ABS_TOL = 2e-5, 1e-9
SHOWN = 40  # differences listed in the failure message
LONG_RUN = 100  # iterations: a maze run longer than this may end either way by rounding


def machine_dependent(where: str, committed) -> bool:
    """Whether the committed value at `where` comes from a run that rounds differently on
    different processors (see the module): CHOMP's counter-top runs, the waypoint
    kernel's runs in the maze, and the step sweep's runs longer than LONG_RUN."""
    if where.startswith(("countertop/results/chomp_", "large_steps/maze/waypoints_")):
        return True
    return bool(
        re.fullmatch(r"large_steps/sweep\[\d+\]", where)
        and isinstance(committed, dict)
        and (committed.get("kernel") == "waypoints" or committed.get("iterations", 0) > LONG_RUN)
    )


def differences(ours, committed, where: str, loose=machine_dependent) -> list[str]:
    """Every quantity at which two JSON values differ, as 'where: ours != committed';
    where `loose(where, committed)` holds, only a dict's keys are compared."""
    if loose(where, committed):
        if isinstance(committed, dict) and isinstance(ours, dict):
            return differences(sorted(ours), sorted(committed), where, lambda *_: False)
        return [] if type(ours) is type(committed) else [f"{where}: {ours!r} != {committed!r}"]
    if isinstance(ours, dict) and isinstance(committed, dict):
        out = [
            f"{where}/{k}: missing from the regenerated output"
            for k in committed.keys() - ours.keys()
        ]
        out += [f"{where}/{k}: not in the committed docs" for k in ours.keys() - committed.keys()]
        for k in ours.keys() & committed.keys():
            out += differences(ours[k], committed[k], f"{where}/{k}", loose)
        return sorted(out)
    if isinstance(ours, list) and isinstance(committed, list):
        if len(ours) != len(committed):
            return [f"{where}: {len(ours)} entries != {len(committed)} committed"]
        out = []
        for i, (a, b) in enumerate(zip(ours, committed, strict=True)):
            out += differences(a, b, f"{where}[{i}]", loose)
        return out
    numbers = (int, float)
    if (
        isinstance(ours, numbers)
        and isinstance(committed, numbers)
        and not isinstance(ours, bool)
        and not isinstance(committed, bool)
    ):
        if math.isclose(ours, committed, rel_tol=REL_TOL, abs_tol=ABS_TOL):
            return []
    elif ours == committed and type(ours) is type(committed):
        return []
    return [f"{where}: {ours!r} != {committed!r} committed"]


def test_differences_name_every_changed_quantity():
    committed = {"a": [1.0, 2.0, {"t": -9.75865, "ok": True}], "b": "x", "c": 3}
    same = {"a": [1.0, 2.00001, {"t": -9.75866, "ok": True}], "b": "x", "c": 3}
    assert differences(same, committed, "kernels") == []
    moved = {"a": [1.0, 2.1, {"t": -9.75865, "ok": 1}], "b": "y", "d": 3}
    assert differences(moved, committed, "kernels") == [
        "kernels/a[1]: 2.1 != 2.0 committed",
        "kernels/a[2]/ok: 1 != True committed",
        "kernels/b: 'y' != 'x' committed",
        "kernels/c: missing from the regenerated output",
        "kernels/d: not in the committed docs",
    ]


def test_machine_dependent_runs_are_compared_in_their_keys_only():
    committed = {"sweep": [{"kernel": "waypoints", "iterations": 149, "collision_free": True}]}
    flipped = {"sweep": [{"kernel": "waypoints", "iterations": 200, "collision_free": False}]}
    assert differences(flipped, committed, "large_steps") == []
    renamed = {"sweep": [{"kernel": "waypoints", "steps": 200, "collision_free": False}]}
    assert differences(renamed, committed, "large_steps") != []
    gaussian = {"sweep": [{"kernel": "gaussian", "iterations": 48}]}
    moved = {"sweep": [{"kernel": "gaussian", "iterations": 47}]}
    assert differences(moved, gaussian, "large_steps") == [
        "large_steps/sweep[0]/iterations: 47 != 48 committed"
    ]


def test_committed_paper_numbers_match_the_code(tmp_path):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(ROOT), env.get("PYTHONPATH")) if p)
    command = [sys.executable, "scripts/reproduce_paper.py", "--out", str(tmp_path)]
    done = subprocess.run(command, cwd=ROOT, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-3000:]
    found = []
    for name in EXPERIMENTS:
        ours = json.loads((tmp_path / f"{name}.json").read_text())
        committed = json.loads((DOCS / f"{name}.json").read_text())
        found += differences(ours, committed, name)
    listed = "\n  ".join(found[:SHOWN])
    more = f"\n  ... and {len(found) - SHOWN} more" if len(found) > SHOWN else ""
    assert not found, (
        f"docs/paper/ no longer matches the code: {len(found)} numbers differ (regenerated "
        f"!= committed):\n  {listed}{more}\nRegenerate with `{REGENERATE}` (it writes "
        "docs/paper/), say in the notes of docs/paper/README.md why the numbers moved, and "
        "commit docs/paper/."
    )
