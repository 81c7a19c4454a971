import importlib.util
from pathlib import Path
from types import ModuleType

import pytest

from rkhs_planner.problem import DEFAULT_SCENE, MBM_DIR
from rkhs_planner.robot import load_panda
from rkhs_planner.scene import load_scene


@pytest.fixture(scope="session")
def robot():
    return load_panda()


@pytest.fixture(scope="session")
def countertop():
    return load_scene(DEFAULT_SCENE)


@pytest.fixture(scope="session")
def mbm_dir():
    """The MotionBenchMaker sample the repo ships (scenes/mbm_panda)."""
    return MBM_DIR


@pytest.fixture(scope="session")
def cross_problems() -> ModuleType:
    """scripts/make_cross_problems.py, loaded as a module: problems nobody has planned."""
    path = Path(__file__).resolve().parent.parent / "scripts" / "make_cross_problems.py"
    spec = importlib.util.spec_from_file_location("make_cross_problems", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
