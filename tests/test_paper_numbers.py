"""docs/paper/ matches the code: the full reproduction, rerun into a temporary directory
with the committed command, gives every committed number again. The JSON files hold no
timings; floats are compared within a relative 2e-5 (they are written to 6 significant
digits), everything else exactly."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

from rkhs_planner.experiments import EXPERIMENTS

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs" / "paper"
REGENERATE = "python scripts/reproduce_paper.py"
REL_TOL, ABS_TOL = 2e-5, 1e-9
SHOWN = 40  # differences listed in the failure message


def differences(ours, committed, where: str) -> list[str]:
    """Every quantity at which two JSON values differ, as 'where: ours != committed'."""
    if isinstance(ours, dict) and isinstance(committed, dict):
        out = [
            f"{where}/{k}: missing from the regenerated output"
            for k in committed.keys() - ours.keys()
        ]
        out += [f"{where}/{k}: not in the committed docs" for k in ours.keys() - committed.keys()]
        for k in ours.keys() & committed.keys():
            out += differences(ours[k], committed[k], f"{where}/{k}")
        return sorted(out)
    if isinstance(ours, list) and isinstance(committed, list):
        if len(ours) != len(committed):
            return [f"{where}: {len(ours)} entries != {len(committed)} committed"]
        out = []
        for i, (a, b) in enumerate(zip(ours, committed, strict=True)):
            out += differences(a, b, f"{where}[{i}]")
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
