"""Tests of trajga_ros.planning.analysis: configuration-space occupancy, first violation."""

from __future__ import annotations

import math

import numpy as np
from trajga_ros.planning.analysis import first_violation, joint_space_occupancy
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm


def test_occupancy_holds_every_obstacle_configuration_and_little_else() -> None:
    arm = TwoLinkArm()
    obstacle = np.array([-0.2, 1.5])
    theta1, theta2, occupied = joint_space_occupancy(arm, Scene(obstacle[None, :]))
    assert occupied.shape == (1, len(theta2), len(theta1))
    assert math.isclose(np.degrees(theta1[1] - theta1[0]), 0.5)

    def cell(q: np.ndarray) -> tuple[int, int]:
        return int(np.argmin(np.abs(theta2 - q[1]))), int(np.argmin(np.abs(theta1 - q[0])))

    # Configurations that touch the obstacle: the tip on it, and link 2 through it.
    touching = [arm.inverse(obstacle)]
    for t1 in np.radians(np.arange(60.0, 100.0, 5.0)):
        elbow = arm.link_lengths[0] * np.array([np.cos(t1), np.sin(t1)])
        d = obstacle - elbow
        if np.hypot(*d) <= arm.link_lengths[1]:
            touching.append(np.array([t1, np.arctan2(d[1], d[0]) - t1]))
    assert len(touching) > 3
    for q in touching:
        assert occupied[(0, *cell(q))], np.degrees(q)
    assert not occupied[(0, *cell(arm.inverse(np.array([1.7, 0.8]))))]
    # A clearance-0 point is a curve in joint space (eq. 1): a thin band of cells.
    assert occupied.mean() < 0.02
    widened = joint_space_occupancy(arm, Scene(obstacle[None, :], clearance=0.2))[2]
    assert widened.mean() > 5 * occupied.mean()
    assert np.all(widened >= occupied)


def test_first_violation_finds_the_colliding_step() -> None:
    arm = TwoLinkArm(joint_limits=np.array([[-math.pi, math.pi], [0.0, math.pi]]))
    scene = Scene(np.array([[0.0, 1.5]]))
    # An arc at radius 1.5 from (1.5, 0) to (-1.5, 0) runs through the obstacle at 90 deg.
    angles = np.radians(np.linspace(0.0, 180.0, 37))
    path = 1.5 * np.stack([np.cos(angles), np.sin(angles)], axis=-1)
    step, q, what = first_violation(arm, scene, path)
    assert 'collides' in what
    assert 16 <= step <= 18
    np.testing.assert_allclose(arm.forward(q), path[step], atol=1e-9)
    assert first_violation(arm, Scene(np.zeros((0, 2))), path) is None
    outside = np.vstack([path[:5], [[3.0, 0.0]]])
    assert first_violation(arm, scene, outside)[2] == 'unreachable'
