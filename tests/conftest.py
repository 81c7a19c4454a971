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
