import pytest

from rkhs_planner.problem import DEFAULT_SCENE
from rkhs_planner.robot import load_panda
from rkhs_planner.scene import load_scene


@pytest.fixture(scope="session")
def robot():
    return load_panda()


@pytest.fixture(scope="session")
def countertop():
    return load_scene(DEFAULT_SCENE)


def mbm_samples_dir():
    """The MotionBenchMaker sample: MBM_PANDA_DIR, or shared/ beside the project."""
    import os
    from pathlib import Path

    if os.environ.get("MBM_PANDA_DIR"):
        return Path(os.environ["MBM_PANDA_DIR"])
    return Path(__file__).resolve().parents[2] / "shared" / "benchmarks" / "mbm_panda"


@pytest.fixture(scope="session")
def mbm_dir():
    path = mbm_samples_dir()
    if not path.is_dir():
        pytest.skip(f"MotionBenchMaker samples not found at {path}")
    return path
