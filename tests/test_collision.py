"""The collision model and its scratch data: one model per robot and scene, shared by every
checker of a problem; one data per checker, so checkers never see each other's placements."""

import numpy as np
import pytest

from rkhs_planner import collision, load_problem
from rkhs_planner.collision import CollisionModel
from rkhs_planner.validation import CollisionChecker


@pytest.fixture(scope="module")
def problem():
    return load_problem()


def test_checkers_of_one_problem_share_the_model_not_the_data(problem):
    first = CollisionChecker(problem.robot, problem.scene)
    verdict_only = CollisionChecker(problem.robot, problem.scene, exact_below=0.0)
    assert first.model is verdict_only.model
    assert first.data is not verdict_only.data
    moved = problem.scene.move("cereal_box", ((0.5, 0.4, 0.9), (0, 0, 0, 1)))
    elsewhere = CollisionChecker(problem.robot, moved)
    assert elsewhere.model is not first.model and elsewhere.scene is moved


def test_the_model_does_not_change(problem):
    model = CollisionChecker(problem.robot, problem.scene).model
    with pytest.raises(AttributeError):
        model.pair_a = model.pair_b
    for a in (model.pair_a, model.pair_b, model.is_self, model.motion_weights):
        with pytest.raises(ValueError):
            a[0] = 0


def test_each_data_holds_its_own_placement(problem):
    """Two users of one model placed at different states answer as if each were alone."""
    model = collision.collision_model(problem.robot, problem.scene)
    a, b = model.create_data(), model.create_data()
    pairs = np.arange(model.scene_pairs.stop)
    collision.place(model, a, problem.start)
    alone = [collision.mesh_distance(model, a, p) for p in pairs]
    collision.place(model, b, problem.goal)
    assert [collision.mesh_distance(model, a, p) for p in pairs] == alone
    assert [collision.mesh_distance(model, b, p) for p in pairs] != alone


def test_a_built_model_checks_as_the_shared_one(problem):
    """`CollisionModel.build` and `collision_model` make the same model; states found
    colliding collide in it, states found free are free pair by pair."""
    built = CollisionModel.build(problem.robot, problem.scene)
    shared = collision.collision_model(problem.robot, problem.scene)
    assert built.names == shared.names and np.array_equal(built.pair_b, shared.pair_b)
    Q = np.linspace(problem.start, problem.goal, 30)
    data = built.create_data()
    hit = collision.first_collision(built, data, Q)
    assert hit is not None and collision.collides(built, data, hit[1])
    assert collision.first_collision(built, data, Q[:1]) is None
    collision.place(built, data, Q[0])
    assert not any(collision.collides(built, data, p) for p in range(len(built.pair_a)))
