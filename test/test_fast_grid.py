"""
The compiled joint grid's edges (trajga_ros.fast.grid_kernel) against the numpy reference.

Random arms, scenes (no obstacle to a few, near the links' reach, with or without a clearance),
margins and cell sizes: every edge of the grid gets the same verdict from
:func:`trajga_ros.fast.grid_kernel.certify_grid` as from the reference's certificate
(:func:`~trajga_ros.robot.two_link.collision.interval_safety_axis_first`), with and without the
second look, on whole grids and tile by tile (many obstacles, large grids); the scenes exercise
both verdicts.
"""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_array_equal
import pytest
from support.kernels import COMPILED
from trajga_ros.planning import cspace
from trajga_ros.robot.two_link.collision import interval_safety_axis_first, Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

pytestmark = COMPILED


def reference_edges(arm, scene, axes, margin, second_look):
    """Certify every grid edge with the numpy certificate, one motion per edge."""
    q1, q2 = np.meshgrid(*axes, indexing='ij')
    along1 = np.stack([np.stack([q1[:-1], q1[1:]], axis=-1), np.stack([q2[:-1], q2[1:]],
                                                                        axis=-1)])
    along2 = np.stack([np.stack([q1[:, :-1], q1[:, 1:]], axis=-1),
                       np.stack([q2[:, :-1], q2[:, 1:]], axis=-1)])
    return tuple(interval_safety_axis_first(motion, arm.link_lengths, scene, margin,
                                            second_look=second_look)[..., 0]
                 for motion in (along1, along2))


@pytest.mark.parametrize('seed', range(12))
def test_the_compiled_grid_matches_the_reference(seed):
    rng = np.random.default_rng(seed)
    arm = TwoLinkArm(link_lengths=rng.uniform(0.5, 1.5, 2))
    reach = arm.outer_radius
    obstacles = rng.uniform(-reach, reach, (int(rng.integers(0, 6)), 2))
    scene = Scene(obstacles, float(rng.choice([0.0, 0.03, 0.15])))
    axes = cspace.grid_axes(arm.joint_limits, float(rng.uniform(0.15, 0.6)))
    margin = float(rng.choice([0.0, 0.01]))
    relevant = scene.relevant_to(reach).obstacles.reshape(-1, 2)
    from trajga_ros.fast import grid_kernel  # after fast.available(): numba's cache set

    for second_look in (True, False):
        compiled = grid_kernel.certify_grid(
            axes[0], axes[1], np.asarray(arm.link_lengths, dtype=float), relevant,
            np.hypot(relevant[:, 0], relevant[:, 1]), scene.clearance, margin, second_look)
        expected = reference_edges(arm, scene, axes, margin, second_look)
        assert_array_equal(compiled[0], expected[0])
        assert_array_equal(compiled[1], expected[1])
        # and the grid search's own entry point takes the compiled path
        edges = cspace.certified_edges(arm, scene, axes, margin, second_look=second_look)
        assert_array_equal(edges[0], expected[0])
        assert_array_equal(edges[1], expected[1])


@pytest.mark.parametrize('seed', range(4))
def test_the_pruned_and_sliced_grids_match_the_reference(seed):
    # Many obstacles (blocks of nodes, each against the obstacles near it) and a few obstacles
    # on a grid of more than SLAB_NODES nodes (slabs): compiled tile by tile.
    rng = np.random.default_rng(100 + seed)
    arm = TwoLinkArm(link_lengths=rng.uniform(0.5, 1.5, 2))
    count, resolution = (40, 0.12) if seed % 2 == 0 else (3, 0.022)
    obstacles = rng.uniform(-arm.outer_radius, arm.outer_radius, (count, 2))
    scene = Scene(obstacles, float(rng.choice([0.0, 0.05])))
    axes = cspace.grid_axes(arm.joint_limits, resolution)
    assert (count > cspace.FEW_OBSTACLES) != (len(axes[0]) * len(axes[1]) > cspace.SLAB_NODES)
    expected = reference_edges(arm, scene, axes, 0.01, True)
    edges = cspace.certified_edges(arm, scene, axes, 0.01)
    assert_array_equal(edges[0], expected[0])
    assert_array_equal(edges[1], expected[1])


def test_the_random_grids_exercise_both_verdicts():
    verdicts = set()
    for seed in range(12):
        rng = np.random.default_rng(seed)
        arm = TwoLinkArm(link_lengths=rng.uniform(0.5, 1.5, 2))
        obstacles = rng.uniform(-arm.outer_radius, arm.outer_radius,
                                (int(rng.integers(0, 6)), 2))
        axes = cspace.grid_axes(arm.joint_limits, 0.3)
        ok1, ok2 = cspace.certified_edges(arm, Scene(obstacles, 0.03), axes, 0.0)
        verdicts |= set(np.unique(np.concatenate([ok1.ravel(), ok2.ravel()])).tolist())
    assert verdicts == {True, False}
