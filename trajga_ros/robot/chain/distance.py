"""
Exact distances (m) from spheres to points, spheres, oriented boxes and finite cylinders.

Each function returns the signed distance between the ball ``|x - c| <= r`` and the obstacle:
positive when apart (the Euclidean distance between the two sets), negative when they overlap
(then ``-`` the depth of the centre inside the obstacle minus ``r``, still a lower bound of
the true distance, which is 0 or below). Every one is exact for the ball and 1-Lipschitz in the
ball's centre, which the continuous certificate relies on (:mod:`.certificate`).

For a box and a cylinder the point distance is the classic one in the obstacle's frame: with
``u = |p_local| - h`` per axis (a cylinder: ``(rho - a, |z| - h)``), ``|max(u, 0)| +
min(max_i u_i, 0)`` (the signed distance of a box, Quilez's ``sdBox``; of a capped cylinder,
``sdCappedCylinder``), then minus ``r``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from trajga_ros.robot.obstacles import Obstacles

FloatArray = NDArray[np.float64]


def _signed_box(u: FloatArray) -> FloatArray:
    """Signed distance from per-axis excesses ``u`` (``(..., k)``): outside norm + inside max."""
    outside = np.linalg.norm(np.maximum(u, 0.0), axis=-1)
    inside = np.minimum(np.max(u, axis=-1), 0.0)
    return outside + inside


def to_points(centers: FloatArray, radii: FloatArray, points: FloatArray) -> FloatArray:
    """Spheres ``(..., s, 3)``, ``(s,)`` to points ``(p, 3)``: ``(..., s, p)``."""
    return np.linalg.norm(centers[..., :, None, :] - points, axis=-1) - radii[:, None]


def to_spheres(centers: FloatArray, radii: FloatArray, other: FloatArray,
               other_radii: FloatArray) -> FloatArray:
    """Spheres to spheres (``other`` ``(o, 3)``, ``other_radii`` ``(o,)``): ``(..., s, o)``."""
    return to_points(centers, radii, other) - other_radii


def to_boxes(centers: FloatArray, radii: FloatArray, box_centers: FloatArray,
             half_sizes: FloatArray, rotations: FloatArray) -> FloatArray:
    """
    Spheres to oriented boxes: ``(..., s, b)``.

    :param rotations: ``(b, 3, 3)``, columns the boxes' axes.
    """
    local = np.einsum('bji,...sbj->...sbi', rotations, centers[..., :, None, :] - box_centers)
    return _signed_box(np.abs(local) - half_sizes) - radii[:, None]


def to_cylinders(centers: FloatArray, radii: FloatArray, cylinder_centers: FloatArray,
                 cylinder_radii: FloatArray, half_lengths: FloatArray,
                 rotations: FloatArray) -> FloatArray:
    """Spheres to finite solid cylinders (axis: ``rotations``' third column): ``(..., s, c)``."""
    local = np.einsum('bji,...sbj->...sbi', rotations,
                      centers[..., :, None, :] - cylinder_centers)
    rho = np.hypot(local[..., 0], local[..., 1])
    u = np.stack([rho - cylinder_radii, np.abs(local[..., 2]) - half_lengths], axis=-1)
    return _signed_box(u) - radii[:, None]


def to_obstacles(centers: FloatArray, radii: FloatArray, obstacles: Obstacles) -> FloatArray:
    """
    Each sphere's least distance (m) to any obstacle: ``(..., s)``; ``+inf`` without obstacles.

    :param centers: ``(..., s, 3)`` world centres; :param radii: ``(s,)``.
    """
    least = np.full(centers.shape[:-1], np.inf)
    parts = []
    if len(obstacles.points):
        parts.append(to_points(centers, radii, obstacles.points))
    if len(obstacles.sphere_centers):
        parts.append(to_spheres(centers, radii, obstacles.sphere_centers,
                                obstacles.sphere_radii))
    if len(obstacles.box_centers):
        parts.append(to_boxes(centers, radii, obstacles.box_centers, obstacles.box_half_sizes,
                              obstacles.box_rotations))
    if len(obstacles.cylinder_centers):
        parts.append(to_cylinders(centers, radii, obstacles.cylinder_centers,
                                  obstacles.cylinder_radii, obstacles.cylinder_half_lengths,
                                  obstacles.cylinder_rotations))
    for part in parts:
        least = np.minimum(least, part.min(axis=-1))
    return least


def obstacle_names(obstacles: Obstacles) -> list[str]:
    """Names of the obstacles in the order of :func:`per_obstacle`'s last axis ('box 2', ...)."""
    return ([f'point {i + 1}' for i in range(len(obstacles.points))]
            + [f'sphere {i + 1}' for i in range(len(obstacles.sphere_centers))]
            + [f'box {i + 1}' for i in range(len(obstacles.box_centers))]
            + [f'cylinder {i + 1}' for i in range(len(obstacles.cylinder_centers))])


def per_obstacle(centers: FloatArray, radii: FloatArray, obstacles: Obstacles) -> FloatArray:
    """Every sphere's distance (m) to every obstacle: ``(..., s, count)``, order of the names."""
    columns = [to_points(centers, radii, obstacles.points),
               to_spheres(centers, radii, obstacles.sphere_centers, obstacles.sphere_radii),
               to_boxes(centers, radii, obstacles.box_centers, obstacles.box_half_sizes,
                        obstacles.box_rotations),
               to_cylinders(centers, radii, obstacles.cylinder_centers,
                            obstacles.cylinder_radii, obstacles.cylinder_half_lengths,
                            obstacles.cylinder_rotations)]
    return np.concatenate(columns, axis=-1)
