"""
Analysis of a scene and a path for the figures: configuration-space occupancy, first violation.

Numpy only. :func:`joint_space_occupancy` samples the configuration-space region of every
obstacle (the paper's Fig. 2 and 7b; eq. 1 for a point that only link 2 reaches);
:func:`first_violation` finds where an end-effector path first fails, to show why a candidate
is infeasible.

**Two joints.** This module is part of the paper's task-space planner for the planar two-link
arm (:mod:`trajga_ros.robot.two_link`): it assumes two joints and that arm's geometry.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from trajga_ros.robot.two_link.collision import interval_safety_axis_first, link_distances, Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Grid step (deg) of the sampled configuration-space obstacles.
JOINT_GRID_STEP_DEG = 0.5


def first_violation(arm: TwoLinkArm, scene: Scene, path: FloatArray
                    ) -> tuple[int, FloatArray, str] | None:
    """
    Find where an end-effector path first fails: unreachable, a joint limit or a collision.

    :param arm: the arm.
    :param scene: the obstacles (m) and clearance (m).
    :param path: end-effector positions (m), shape ``(n, 2)``.
    :return: ``(step, joint angles (rad), what failed)``: the pose is where a colliding step
        begins, or the last valid one before an invalid sample; None when the whole path is
        valid.
    """
    q = arm.inverse(path)
    valid = arm.within_limits(q)
    # A step collides when it joins two valid samples and fails the continuous check.
    colliding = ~interval_safety_axis_first(q.T, arm.link_lengths, scene) & valid[:-1] & valid[1:]
    bad = ~valid | np.concatenate([colliding, [False]])
    if not bad.any():
        return None
    step = int(np.argmax(bad))
    if not valid[step]:
        what = 'unreachable' if np.isnan(q[step]).any() else 'outside the joint limits'
        return step, q[max(step - 1, 0)], what
    return step, q[step], f'collides before step {step + 1}'


def joint_space_occupancy(arm: TwoLinkArm, scene: Scene, step_deg: float = JOINT_GRID_STEP_DEG,
                          margin_deg: float = 10.0, max_cells: int = 1500
                          ) -> tuple[FloatArray, FloatArray, BoolArray]:
    """
    Sample the configuration-space region of every obstacle on a joint grid.

    A cell is marked when some configuration inside it may bring a link within the clearance of
    the obstacle: its centre's distance is at most the clearance plus how far a link point can
    move within half a cell (``(L1 + L2) h1 + L2 h2``, ``h`` the half-steps in rad). The region
    is thus never drawn smaller than it is; a clearance-0 obstacle, a curve in joint space
    (eq. 1), shows as a band about one cell wide.

    :param arm: the arm; the grid covers its joint limits and ``margin_deg`` on every side.
    :param scene: the obstacles (m) and clearance (m).
    :param step_deg: the grid step (deg), coarsened when an axis would get more than
        ``max_cells`` cells.
    :param margin_deg: how far (deg) the grid extends beyond the joint limits.
    :param max_cells: the most cells along one axis.
    :return: ``(theta1, theta2, occupied)``: the cell centres of each axis (rad), shapes
        ``(n1,)`` and ``(n2,)``, and one boolean image per obstacle, shape ``(o, n2, n1)``.
    """
    axes = []
    for lower, upper in np.degrees(arm.joint_limits):
        lower, upper = lower - margin_deg, upper + margin_deg
        step = max(step_deg, (upper - lower) / max_cells)
        count = int(math.ceil((upper - lower) / step))
        axes.append(np.radians(lower + step * (np.arange(count) + 0.5)))
    theta1, theta2 = axes
    q = np.stack(np.meshgrid(theta1, theta2, indexing='xy'), axis=-1)
    half1, half2 = (theta1[1] - theta1[0]) / 2.0, (theta2[1] - theta2[0]) / 2.0
    l1, l2 = arm.link_lengths
    pad = (l1 + l2) * half1 + l2 * half2
    occupied = np.zeros((len(scene.obstacles),) + q.shape[:2], dtype=bool)
    for i, point in enumerate(scene.obstacles):  # one at a time: memory stays one image
        distances = link_distances(q, arm.link_lengths, point[None, :])
        occupied[i] = np.any(distances[..., 0] <= scene.clearance + pad, axis=-1)
    return theta1, theta2, occupied
