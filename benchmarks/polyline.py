"""
Execution time of a joint polyline that stops at every corner.

A polyline with corners (OMPL's paths, the grid's staircases) is certified collision-free only
along its straight segments; blending a corner would leave the certified path. So the arm
comes to rest at every vertex where the direction changes by more than :data:`CORNER_ANGLE`
and moves along each straight run with the fastest rest-to-rest profile allowed by the joint
limits: the run ``q = a + s d``, ``s`` in ``[0, 1]``, has ``|qdot_j| = |d_j| sdot`` and
``|qddot_j| = |d_j| sddot``, so ``sdot <= V = min_j vmax_j / |d_j|`` and
``sddot <= A = min_j amax_j / |d_j|`` (the slowest joint limits the run), giving a
trapezoidal profile of duration ``1 / V + V / A`` when ``V^2 / A < 1`` and a triangular one of
duration ``2 / sqrt(A)`` otherwise. Collinear runs are merged first: a vertex on a straight
line is no corner.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]

#: A change of direction (rad) larger than this is a corner where the arm must stop. Floating
#: point noise on collinear vertices stays orders of magnitude below it.
CORNER_ANGLE = 1e-3


def merge_collinear(q_path: ArrayLike, corner_angle: float = CORNER_ANGLE) -> FloatArray:
    """
    Drop repeated vertices and vertices where the path goes straight on.

    :param q_path: joint angles (rad), shape ``(n, dof)``.
    :param corner_angle: the smallest change of direction (rad) kept as a corner.
    :return: the corners, start and end included, shape ``(m, dof)``.
    """
    q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
    if len(q_path) < 2:
        return q_path.copy()
    keep = np.concatenate([[True], np.linalg.norm(np.diff(q_path, axis=0), axis=1) > 1e-12])
    q_path = q_path[keep]
    if len(q_path) < 3:
        return q_path
    corners = [q_path[0]]
    # Compare every segment with the first one of the current run, not with its predecessor:
    # a slow drift then ends the run too, so a merged run never strays from the polyline by
    # more than its length times ``corner_angle``.
    run = None
    for a, b in zip(q_path[:-1], q_path[1:]):
        step = (b - a) / np.linalg.norm(b - a)
        if run is None:
            run = step
        elif math.acos(min(1.0, max(-1.0, float(run @ step)))) > corner_angle:
            corners.append(a)
            run = step
    corners.append(q_path[-1])
    return np.array(corners)


def segment_duration(displacement: ArrayLike, max_velocity: ArrayLike,
                     max_acceleration: ArrayLike) -> float:
    """
    Fastest rest-to-rest time (s) along one straight joint-space segment.

    :param displacement: joint change ``d`` (rad), shape ``(dof,)``.
    :param max_velocity: per-joint velocity limits (rad/s), scalar or ``(dof,)``.
    :param max_acceleration: per-joint acceleration limits (rad/s^2), scalar or ``(dof,)``.
    """
    d = np.abs(np.asarray(displacement, dtype=float))
    moving = d > 0.0
    if not moving.any():
        return 0.0
    vmax = np.broadcast_to(np.asarray(max_velocity, dtype=float), d.shape)
    amax = np.broadcast_to(np.asarray(max_acceleration, dtype=float), d.shape)
    v = float(np.min(vmax[moving] / d[moving]))
    a = float(np.min(amax[moving] / d[moving]))
    if v * v / a >= 1.0:
        return 2.0 / math.sqrt(a)
    return 1.0 / v + v / a


def polyline_duration(q_path: ArrayLike, max_velocity: ArrayLike, max_acceleration: ArrayLike,
                      corner_angle: float = CORNER_ANGLE) -> tuple[float, int]:
    """
    Compute the time (s) a polyline takes, stopping at each corner, and count the corners.

    :param q_path: joint angles (rad), shape ``(n, dof)``.
    :param max_velocity: per-joint velocity limits (rad/s), scalar or ``(dof,)``.
    :param max_acceleration: per-joint acceleration limits (rad/s^2), scalar or ``(dof,)``.
    :return: ``(duration, corners)``; ``corners`` counts the stops between start and end.
    """
    corners = merge_collinear(q_path, corner_angle)
    dof = corners.shape[1]
    vmax = np.broadcast_to(np.asarray(max_velocity, dtype=float), (dof,))
    amax = np.broadcast_to(np.asarray(max_acceleration, dtype=float), (dof,))
    total = sum(segment_duration(b - a, vmax, amax) for a, b in zip(corners[:-1], corners[1:]))
    return float(total), max(0, len(corners) - 2)
