"""
The check that the CDR bytes written by :mod:`~trajga_ros.ros.messages.cdr` are the messages.

Samples are converted both ways, with :mod:`~trajga_ros.ros.messages.conversions` and rclpy's
deserialisation of the bytes :mod:`~trajga_ros.ros.messages.cdr` writes; the planner publishes
the bytes only when both agree (:class:`trajga_ros.ros.planner.publishers.PlannerPublishers`).
Kept apart from both modules so that neither imports the other.
"""

from __future__ import annotations

import functools

from builtin_interfaces.msg import Time
from nav_msgs.msg import Path
import numpy as np
from rclpy.serialization import deserialize_message
from trajectory_msgs.msg import JointTrajectory
from trajga_ros.core.timing import Trajectory
from trajga_ros.ros.messages.cdr import path_to_cdr, trajectory_to_cdr
from trajga_ros.ros.messages.conversions import ee_path_to_path, trajectory_to_msg


@functools.lru_cache(maxsize=1)
def serialisation_matches() -> bool:
    """Tell whether the middleware reads the bytes written here as the messages they stand for."""
    rng = np.random.default_rng(0)
    sample = Trajectory(np.array([0.0, 0.25, 1.0 + 1e-10, 1.0 + 2e-10, 3.5]),
                        rng.normal(size=(5, 2)), rng.normal(size=(5, 2)),
                        rng.normal(size=(5, 2)))
    stamp = Time(sec=12, nanosec=345)
    try:
        for frame_id, names, signs in (('base_link', ['joint1', 'joint2'], None),
                                       ('', ['a', 'élbow'], [1.0, -1.0])):
            expected = trajectory_to_msg(sample, names, frame_id, signs)
            if deserialize_message(trajectory_to_cdr(sample, names, frame_id, signs),
                                   JointTrajectory) != expected:
                return False
            expected = ee_path_to_path(sample.q, frame_id, stamp, sample.qd[:, 0])
            if deserialize_message(path_to_cdr(sample.q, frame_id, stamp, sample.qd[:, 0]),
                                   Path) != expected:
                return False
    except Exception:  # noqa: BLE001 - any failure means: publish the messages instead
        return False
    return True
