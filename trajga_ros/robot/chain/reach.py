"""
How far from its base a chain's collision covering can reach: the ball a cloud is cropped to.

A covering sphere of segment ``s`` has its centre at ``o_s + R_s c`` (``c`` its centre in the
segment's frame), where the segment's origin ``o_s = sum_{m <= s} R_{m-1} t(P_m)`` plus the
travel of the prismatic joints ``m <= s`` along their axes. By the triangle inequality, at any
configuration ``|o_s + R_s c| + r <= sum_{m <= s} |t(P_m)| + sum_{prismatic m <= s} max|q_m|
+ |c| + r``; the largest of these over the spheres bounds the whole covering. No point of a
cloud farther than that (plus the clearance) from the base frame's origin can touch the robot.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from trajga_ros.robot.chain.collision import SphereModel
from trajga_ros.robot.chain.model import ChainModel

FloatArray = NDArray[np.float64]


def covering_reach(model: ChainModel, spheres: SphereModel) -> float:
    """
    Bound (m) the distance of every covering sphere's points from the base frame's origin.

    :return: ``max_k (sum_{m <= s_k} |t(P_m)| + travel + |c_k| + r_k)`` (the module docstring);
        0 for a covering without spheres.
    """
    if len(spheres.radii) == 0:
        return 0.0
    offset = np.linalg.norm(model.offsets[:, :3, 3], axis=1)
    travel = np.where(model.prismatic, np.max(np.abs(model.limits), axis=1), 0.0)
    # Segment s (-1 = base) reaches through the offsets and travel of joints 0 .. s.
    chain = np.concatenate([[0.0], np.cumsum(offset + travel)])
    bound = chain[spheres.segment + 1] + np.linalg.norm(spheres.local, axis=1) + spheres.radii
    return float(bound.max())


def reach_region(robot: object, margin: float = 0.0) -> tuple[FloatArray, float]:
    """
    Return the ball ``(centre (3,), radius)`` (m) outside of which nothing can touch ``robot``.

    :param robot: a :class:`~trajga_ros.robot.chain.robot.ChainRobot` (``model``, ``spheres``).
    :param margin: added to the radius (m), e.g. the planner's clearance.
    """
    return np.zeros(3), covering_reach(robot.model, robot.spheres) + float(margin)
