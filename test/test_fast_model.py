"""
The compiled path model (trajga_ros.fast) against the numpy reference, on random scenes.

Every scene draws an arm (link lengths, narrow or wide joint-1 ranges, elbow), obstacles (none
to many, with or without a clearance), ends (some on the edge of the reach: flat ends), the path
space, ``k = 0..8`` and few to many steps; every population mixes random candidates with
candidates near the straight joint motion (mostly feasible). Compiled and reference must agree:
the same violation counts (so the same feasibility), costs within 1e-9 relative.
"""

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest
from support.kernels import COMPILED
from trajga_ros import fast
from trajga_ros.planning import PathModel, PlanningProblem, warm
from trajga_ros.robot.two_link import certify
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

pytestmark = COMPILED

LIMITS = (np.array([[0.0, np.pi], [0.0, np.pi]]), np.array([[-np.pi, np.pi], [-2.5, 2.5]]),
          np.array([[-2 * np.pi, 2 * np.pi], [0.0, np.pi]]),
          np.array([[-1.0, 4.0], [-np.pi, 0.0]]), np.array([[0.3, 2.0], [0.2, 2.8]]))


def random_model(seed):
    """Draw a random problem, its start configuration and a path model over it."""
    rng = np.random.default_rng(seed)
    lengths = rng.uniform(0.2, 1.5, 2)
    limits = LIMITS[seed % len(LIMITS)]
    elbow = 'up' if limits[1, 1] <= 0 else ('down' if limits[1, 0] >= 0 else
                                            rng.choice(['up', 'down']))
    arm = TwoLinkArm(lengths, limits, elbow)
    ends = rng.uniform(limits[:, 0], limits[:, 1], (2, 2))
    ends[:, 1] = np.abs(ends[:, 1]) * (1 if elbow == 'down' else -1)
    if seed % 3 == 0:
        # An end on the edge of the reach: the stretched (or folded) arm, flat ends.
        ends[seed % 2, 1] = 0.0 if elbow == 'down' or seed % 4 else -0.0
    ends[:, 1] = np.clip(ends[:, 1], *limits[1])
    count = (0, 1, 4, 30, 120)[seed % 5]
    reach = lengths.sum()
    radius = reach * np.sqrt(rng.uniform(0.0, 1.1, count))
    angle = rng.uniform(-np.pi, np.pi, count)
    obstacles = np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=-1)
    clearance = (0.0, 0.02 * reach, 0.06 * reach)[seed % 3]
    problem = PlanningProblem(arm=arm, scene=Scene(obstacles, clearance),
                              start=arm.forward(ends[0]), target=arm.forward(ends[1]),
                              mu=rng.uniform(0, 1), interior_points=seed % 9,
                              steps=int(rng.choice([1, 3, 7, 20, 40, 90])))
    space = ('cartesian', 'polar')[(seed // 2) % 2]
    q_target = ends[1] if seed % 4 == 1 else None
    return problem, PathModel(problem, ends[0], space, q_target), rng


def population(problem, model, rng, n=60):
    """Random candidates in the workspace box, and some along the straight joint motion."""
    k = problem.interior_points
    box = problem.arm.workspace_bounds()
    values = rng.uniform(np.tile(box[:, 0], k), np.tile(box[:, 1], k), (n, 2 * k))
    if k:
        along = model.values_along(np.stack([model.q_start, problem.arm.inverse(
            problem.target)]))
        values[: n // 2] = along + rng.normal(0, 0.01, (n // 2, 2 * k))
    return values


def reference(model, call, *args, **kwargs):
    model.compiled = False
    try:
        return call(*args, **kwargs)
    finally:
        model.compiled = True


@pytest.mark.parametrize('seed', range(120))
def test_evaluate_matches_the_reference(seed):
    problem, model, rng = random_model(seed)
    values = population(problem, model, rng)
    assert model.compiled
    cost, violation = model.evaluate(values)
    expected_cost, expected_violation = reference(model, model.evaluate, values)
    assert_array_equal(violation, expected_violation)
    assert_allclose(cost, expected_cost, rtol=1e-9, atol=1e-12, equal_nan=True)
    margin_cost, margin_violation = model.evaluate(values, margin=0.01, steps=13)
    expected = reference(model, model.evaluate, values, margin=0.01, steps=13)
    assert_array_equal(margin_violation, expected[1])
    assert_allclose(margin_cost, expected[0], rtol=1e-9, atol=1e-12, equal_nan=True)


@pytest.mark.parametrize('seed', range(0, 120, 7))
def test_joint_paths_and_the_dense_check_match_the_reference(seed):
    problem, model, rng = random_model(seed)
    values = population(problem, model, rng, 8)
    xy, q, valid = model.joint_paths(values, 50)
    expected_xy, expected_q, expected_valid = reference(model, model.joint_paths, values, 50)
    assert_array_equal(valid, expected_valid)
    assert_allclose(q, expected_q, rtol=0, atol=1e-9, equal_nan=True)
    assert_allclose(xy, expected_xy, rtol=0, atol=1e-9, equal_nan=True)
    for depth, second_look in ((0, False), (0, True), (3, True)):
        safe = model.certified(expected_q, problem.execution_margin, depth, second_look)
        assert_array_equal(safe, reference(model, model.certified, expected_q,
                                           problem.execution_margin, depth, second_look))


def test_the_random_scenes_exercise_both_outcomes():
    """The comparison above means something: feasible and infeasible candidates both occur."""
    feasible = infeasible = 0
    for seed in range(0, 120, 5):
        problem, model, rng = random_model(seed)
        _, violation = model.evaluate(population(problem, model, rng))
        feasible += int(np.sum(violation == 0))
        infeasible += int(np.sum(violation > 0))
    assert feasible > 50 and infeasible > 50


def test_disabled_by_the_environment(monkeypatch):
    monkeypatch.setenv(fast.DISABLE_VARIABLE, '1')
    assert not fast.available()
    problem, model, _ = random_model(4)
    assert not PathModel(problem, model.q_start).compiled
    assert warm.warm_up() == 0.0


@pytest.mark.parametrize('seed', range(0, 120, 11))
def test_the_drop_in_continuous_check_matches_the_reference(seed):
    from trajga_ros.robot.two_link.collision import interval_safety_axis_first

    problem, model, rng = random_model(seed)
    q = rng.uniform(-3, 3, (2, 3, 4, 9))
    scene = problem.scene
    for depth, second_look in ((0, False), (2, True)):
        assert_array_equal(
            certify.interval_safety_axis_first(q, problem.arm.link_lengths, scene, 0.01, depth,
                                            second_look),
            interval_safety_axis_first(q, problem.arm.link_lengths, scene, 0.01, depth,
                                       second_look))


def test_candidates_of_the_wrong_shape_are_refused():
    problem, model, rng = random_model(7)
    with pytest.raises(ValueError, match='shape'):
        model.evaluate(np.zeros((3, 2 * problem.interior_points + 2)))
    with pytest.raises(ValueError, match='shape'):
        model.joint_paths(np.zeros(2 * problem.interior_points), 10)
