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


def _hull_bounds_against_coal(robot, scene, Q):
    """(compiled bounds, coal's hull distances) of every pair at every state of Q."""
    checker = CollisionChecker(robot, scene)
    n_pairs = len(checker.model.pair_a)
    state = np.repeat(np.arange(len(Q)), n_pairs)
    pair = np.tile(np.arange(n_pairs), len(Q))
    bounds = checker.hull_bounds(Q, state, pair)
    coal_hulls = np.empty(len(state))
    for k, q in enumerate(Q):
        checker.place(q)
        coal_hulls[k * n_pairs : (k + 1) * n_pairs] = [
            checker.hull_distance(p) for p in range(n_pairs)
        ]
    return bounds, coal_hulls


@pytest.mark.parametrize("klass", ["bookshelf_thin", "table_under_pick", "cage"])
def test_compiled_hull_bounds_are_coals_hull_distance_from_below(mbm_dir, klass):
    """The certificate's middle level: for the Panda's mesh hulls and finger boxes against
    the benchmark's boxes and cylinders, and against themselves, the compiled bound never
    exceeds coal's distance of the same convex shapes (beyond coal's own rounding) and is
    within 0.1% of it (hull_bounds.RELATIVE), at random configurations and near start and
    goal."""
    problem = load_problem(
        mbm_dir / klass / "scene0007.yaml", mbm_dir / klass / "request0007.yaml", finger=0.065
    )
    robot, rng = problem.robot, np.random.default_rng(7)
    Q = robot.lower + (robot.upper - robot.lower) * rng.random((30, robot.dof))
    near = np.concatenate([problem.start, problem.goal]).reshape(2, 1, -1)
    near = near + 0.05 * rng.standard_normal((2, 15, robot.dof))
    Q = np.clip(np.concatenate([Q, near.reshape(-1, robot.dof)]), robot.lower, robot.upper)
    bounds, coal_hulls = _hull_bounds_against_coal(robot, problem.scene, Q)
    apart = coal_hulls > 0.0
    assert apart.sum() > 1000 and (~apart).sum() > 0
    assert np.all(bounds <= coal_hulls + 1e-9)
    assert np.all(bounds[apart] >= (1.0 - 1e-3) * coal_hulls[apart] - 1e-6)
    assert np.all(bounds[~apart] <= 0.0)


def test_compiled_hull_bounds_take_capsules_and_cylinders():
    """The planar arm's capsule links among the random scenes' upright cylinders."""
    from rkhs_planner.planar import planar_arm, random_scene

    robot, rng = planar_arm(), np.random.default_rng(3)
    Q = robot.lower + (robot.upper - robot.lower) * rng.random((200, robot.dof))
    bounds, coal_hulls = _hull_bounds_against_coal(robot, random_scene(5), Q)
    apart = coal_hulls > 0.0
    assert apart.sum() > 100 and (~apart).sum() > 0
    assert np.all(bounds <= coal_hulls + 1e-9)
    assert np.all(bounds[apart] >= (1.0 - 1e-3) * coal_hulls[apart] - 1e-6)


def test_hull_bounds_ask_coal_for_shapes_the_compiled_gjk_does_not_take(problem):
    """A geometry marked as a shape the compiled GJK does not take gets coal's signed hull
    distance, the others the compiled bound."""
    from rkhs_planner import hull_bounds

    checker = CollisionChecker(problem.robot, problem.scene)
    model = checker.model
    (kind, *shape), *rest = model.hull_arrays
    other = kind.copy()
    other[0] = hull_bounds.OTHER  # the base link's hull
    marked = CollisionModel(**{f: getattr(model, f) for f in model.__dataclass_fields__})
    object.__setattr__(marked, "hull_arrays", ((other, *shape), *rest))
    marked_checker = CollisionChecker(problem.robot, problem.scene)
    q = problem.start
    pairs = np.arange(len(model.pair_a))
    state = np.zeros(len(pairs), np.int64)
    compiled = checker.hull_bounds(q[None], state, pairs)
    mixed = collision.hull_lower_bounds(marked, marked_checker.data, q[None], state, pairs)
    checker.place(q)
    coal_hulls = np.array([checker.hull_distance(p) for p in pairs])
    base = model.pair_a == 0
    assert base.any() and np.array_equal(mixed[base], coal_hulls[base])
    assert np.array_equal(mixed[~base], compiled[~base])
