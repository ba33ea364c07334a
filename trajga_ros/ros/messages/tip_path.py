"""
A serial arm's tip path as a ``nav_msgs/Path``: 3-D positions and the tip's orientations.

The two-link arm's path is planar (:func:`trajga_ros.ros.messages.conversions.ee_path_to_path`);
a chain's ``ee_path`` is ``(n, 3)`` (m) and its orientations come from the forward kinematics
of its joint path (unit quaternions x, y, z, w).
"""

from __future__ import annotations

from builtin_interfaces.msg import Time
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path
import numpy as np
from numpy.typing import ArrayLike


def tip_path_to_path(positions: ArrayLike, frame_id: str, stamp: Time | None = None,
                     orientations: ArrayLike | None = None) -> Path:
    """
    Build a ``nav_msgs/Path`` through tip positions.

    :param positions: ``(n, 3)`` (m); ``n`` may be 0 (an empty path).
    :param frame_id: the frame of the path and of every pose.
    :param stamp: the stamp of the path and of every pose (default: zero).
    :param orientations: ``(n, 4)`` unit quaternions (x, y, z, w); default the identity.
    :raises ValueError: when the shapes differ.
    """
    xyz = np.asarray(positions, dtype=float).reshape(-1, 3)
    quaternions = np.tile([0.0, 0.0, 0.0, 1.0], (len(xyz), 1)) if orientations is None \
        else np.asarray(orientations, dtype=float).reshape(-1, 4)
    if len(quaternions) != len(xyz):
        raise ValueError(f'{len(xyz)} positions but {len(quaternions)} orientations')
    msg = Path()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    for (x, y, z), (qx, qy, qz, qw) in zip(xyz.tolist(), quaternions.tolist()):
        pose = PoseStamped()
        pose.header = msg.header
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = x, y, z
        pose.pose.orientation.x, pose.pose.orientation.y = qx, qy
        pose.pose.orientation.z, pose.pose.orientation.w = qz, qw
        msg.poses.append(pose)
    return msg
