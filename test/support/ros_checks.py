"""
The independent collision check of a joint path, over thousands of obstacles.

:func:`independent_violations` runs :func:`benchmarks.independent_check.path_violations` (written
apart from the core) over the obstacles that can matter, in chunks, for the tests of what the
ROS layer published and executed.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

from benchmarks.independent_check import densify, path_violations

ARM = TwoLinkArm()


def independent_violations(q: np.ndarray, obstacles: Any, clearance: float,
                           chunk: int = 500) -> tuple[int, int]:
    """
    Run the independent check over the obstacles that can matter, in chunks.

    Every link lies in the bounding box of the base, elbow and tip positions along the dense
    path, so an obstacle farther than the clearance outside that box can neither be too close
    nor be swept over: leaving it out changes nothing but the time (10,000 obstacles at once
    take gigabytes and ten seconds).

    :param q: joint path of the paper's arm (rad), shape ``(n, 2)``.
    :param obstacles: point obstacles (m), shape ``(m, 2)``.
    :param clearance: the distance (m) every link must keep.
    :return: ``(samples too close, obstacles swept over)``; ``(0, 0)`` when the path is safe.
    """
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    joints = ARM.joint_positions(densify(q, np.radians(0.05))).reshape(-1, 2)
    low, high = joints.min(axis=0) - clearance, joints.max(axis=0) + clearance
    obstacles = obstacles[np.all((obstacles >= low) & (obstacles <= high), axis=1)]
    close = crossings = 0
    for first in range(0, len(obstacles), chunk):
        a, b = path_violations(q, ARM.link_lengths, obstacles[first:first + chunk], clearance)
        close, crossings = close + a, crossings + b
    return close, crossings
