"""
The joint-space grid search (planning/cspace.py): certified paths, the L1 optimum, the pruning.

Every path it returns is checked by the independent dense checker; benchmarks/grid.py uses the
same search, so config/optima.yaml (checked in test_benchmarks.py) pins its optimum too.
"""

import math

import numpy as np
from numpy.testing import assert_allclose
import pytest
from support.scenes import known_path_problem
from trajga_ros.planning import cspace
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

from benchmarks.independent_check import path_violations

ARM = TwoLinkArm()


def test_without_obstacles_the_optimum_is_the_straight_motion():
    """Any monotone staircase has the L1 length of the straight motion, whatever the cells."""
    rng = np.random.default_rng(0)
    for _ in range(5):
        ends = rng.uniform(0.1, 3.0, (2, 2))
        weights = np.array([0.3, 0.7])
        found = cspace.search(ARM, Scene([]), weights, ends[:1], ends[1:], math.radians(3.0))
        assert found.found
        assert found.cost == pytest.approx(np.abs(ends[1] - ends[0]) @ weights, abs=1e-9)
        assert_allclose(found.path[[0, -1]], ends)


@pytest.mark.parametrize('seed', range(4))
def test_every_grid_path_passes_the_independent_check(seed):
    problem, _ = known_path_problem(seed, 6, 0.02, 2)
    arm, scene = problem.arm, problem.scene
    q_start, q_target = arm.inverse(problem.start), arm.inverse(problem.target)
    found = cspace.search(arm, scene, [0.5, 0.5], q_start[None], q_target[None],
                          math.radians(2.0), 0.001)
    assert found.found
    assert path_violations(found.path, arm.link_lengths, scene.obstacles, 0.02) == (0, 0)
    steps = np.abs(np.diff(found.path, axis=0))
    assert np.all(steps.max(axis=1) <= max(found.steps) + 1e-12)


def test_several_starts_and_targets_take_the_cheapest_pair():
    weights = np.array([0.5, 0.5])
    starts = np.array([[0.2, 1.0], [2.5, 1.0]])
    targets = np.array([[2.9, 0.5], [0.4, 1.2]])
    found = cspace.search(ARM, Scene([]), weights, starts, targets, math.radians(2.0))
    assert (found.start, found.target) == (0, 1)
    assert found.cost == pytest.approx(0.5 * (0.2 + 0.2))


@pytest.mark.parametrize('mu', [0.0, 1.0])
def test_mu_of_0_or_1_still_finds_a_path(mu):
    """Edges that cost nothing in T keep a tie-break, or Dijkstra would drop them."""
    scene = Scene(np.array([[-0.2, 1.5]]), 0.0)
    q_start, q_target = ARM.inverse([1.7, 0.8]), ARM.inverse([-1.8, 0.2])
    found = cspace.search(ARM, scene, [mu, 1.0 - mu], q_start[None], q_target[None],
                          math.radians(1.0))
    assert found.found
    assert path_violations(found.path, ARM.link_lengths, scene.obstacles, 0.0) == (0, 0)
    moved = np.abs(np.diff(found.path, axis=0)).sum(axis=0)
    assert found.cost == pytest.approx(moved @ [mu, 1.0 - mu])


def test_the_pruning_certifies_what_the_plain_check_certifies(monkeypatch):
    rng = np.random.default_rng(2)
    radii, angles = rng.uniform(0.2, 1.95, 60), rng.uniform(0.0, np.pi, 60)
    scene = Scene(np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1), 0.01)
    axes = cspace.grid_axes(ARM.joint_limits, math.radians(3.0))
    pruned = cspace.certified_edges(ARM, scene, axes, 0.001)
    monkeypatch.setattr(cspace, 'BLOCK', 10_000)          # one block: every obstacle checked
    monkeypatch.setattr(cspace, 'near_obstacles',
                        lambda arm, obstacles, centres, *_: np.ones((len(centres),
                                                                     len(obstacles)), bool))
    plain = cspace.certified_edges(ARM, scene, axes, 0.001)
    for mine, theirs in zip(pruned, plain):
        np.testing.assert_array_equal(mine, theirs)
    assert 0 < pruned[0].sum() < pruned[0].size


def test_a_request_to_stop_abandons_the_search():
    rng = np.random.default_rng(1)
    scene = Scene(rng.uniform(-2.0, 2.0, (50, 2)), 0.0)
    assert cspace.search(ARM, scene, [0.5, 0.5], [[0.1, 0.5]], [[3.0, 0.5]],
                         math.radians(1.0), should_stop=lambda: True) is None
