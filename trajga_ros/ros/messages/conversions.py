"""
Every conversion between ROS messages and the numpy arrays of the core, in one place.

Units are SI (REP 103): metres, radians, seconds. The world is planar: incoming poses give their
``(x, y)``; z and the orientation are ignored but must be finite like every other field.
Outgoing poses have ``z = 0`` and, where one is known, the end-effector's orientation as a yaw
about +Z. Functions that read a message raise ``ValueError`` with a reason a user can act on.
No node and no graph here: everything is unit-tested without one.
"""

from __future__ import annotations

from collections.abc import Sequence
import math

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Pose, PoseArray, PoseStamped
from nav_msgs.msg import Path
import numpy as np
from numpy.typing import ArrayLike, NDArray
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from trajga_ros.core.timing import Trajectory
from trajga_ros.ros.messages import cdr

FloatArray = NDArray[np.float64]

_NS_PER_S = 1_000_000_000


# --- time -------------------------------------------------------------------------------------

def duration_from_seconds(seconds: float) -> Duration:
    """
    Convert seconds to a ``builtin_interfaces/Duration``, rounded to the nanosecond.

    :raises ValueError: for a non-finite value.
    """
    if not math.isfinite(seconds):
        raise ValueError(f'a duration must be finite, got {seconds}')
    sec, nanosec = divmod(int(round(seconds * _NS_PER_S)), _NS_PER_S)
    return Duration(sec=sec, nanosec=nanosec)


def seconds_from_duration(duration: Duration) -> float:
    """Convert a ``builtin_interfaces/Duration`` to seconds."""
    return duration.sec + duration.nanosec * 1e-9


def nanoseconds_from_time(stamp: Time) -> int:
    """Convert a ``builtin_interfaces/Time`` to integer nanoseconds (0 is the zero stamp)."""
    return stamp.sec * _NS_PER_S + stamp.nanosec


def time_from_nanoseconds(nanoseconds: int) -> Time:
    """Convert integer nanoseconds to a ``builtin_interfaces/Time``."""
    sec, nanosec = divmod(int(nanoseconds), _NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


# --- poses ------------------------------------------------------------------------------------

def _pose_values(pose: Pose) -> list[float]:
    p, o = pose.position, pose.orientation
    return [p.x, p.y, p.z, o.x, o.y, o.z, o.w]


def pose_to_xy(pose: Pose, what: str = 'pose') -> FloatArray:
    """
    Read the planar position ``(x, y)`` (m) of a pose.

    :param what: how the pose is named in the error message, e.g. ``'goal'``.
    :raises ValueError: when any field of the pose (z and orientation included) is NaN or
        infinite.
    """
    values = _pose_values(pose)
    if not all(math.isfinite(v) for v in values):
        raise ValueError(f'{what} has a non-finite value (NaN or inf) in its position or '
                         f'orientation: position ({pose.position.x}, {pose.position.y}, '
                         f'{pose.position.z})')
    return np.array(values[:2])


def xy_to_pose(xy: ArrayLike, yaw: float = 0.0) -> Pose:
    """
    Build a pose at ``(x, y, 0)`` (m) turned by ``yaw`` (rad) about +Z.

    :param xy: the position, shape ``(2,)``.
    :param yaw: heading about +Z (rad).
    """
    x, y = (float(v) for v in np.asarray(xy, dtype=float).reshape(2))
    pose = Pose()
    pose.position.x, pose.position.y = x, y
    pose.orientation.z = math.sin(0.5 * yaw)
    pose.orientation.w = math.cos(0.5 * yaw)
    return pose


def pose_stamped(xy: ArrayLike, frame_id: str, stamp: Time | None = None,
                 yaw: float = 0.0) -> PoseStamped:
    """
    Build a ``PoseStamped`` at ``(x, y)`` (m) in ``frame_id``.

    :param stamp: the header stamp (default: zero).
    """
    msg = PoseStamped(pose=xy_to_pose(xy, yaw))
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    return msg


def pose_array_to_points(msg: PoseArray) -> FloatArray:
    """
    Read point obstacles: the ``(x, y)`` (m) of every pose of a ``PoseArray``.

    :return: shape ``(n, 2)``; ``(0, 2)`` for an empty array.
    :raises ValueError: naming the first pose that has a non-finite field.
    """
    points = [pose_to_xy(pose, f'obstacle {i}') for i, pose in enumerate(msg.poses)]
    return np.array(points, dtype=float).reshape(-1, 2)


def points_to_pose_array(points: ArrayLike, frame_id: str,
                         stamp: Time | None = None) -> PoseArray:
    """
    Build a ``PoseArray`` of point obstacles at ``(x, y)`` (m), shape ``(n, 2)``.

    :param stamp: the header stamp (default: zero).
    """
    msg = PoseArray()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.poses = [xy_to_pose(point) for point in np.asarray(points, dtype=float).reshape(-1, 2)]
    return msg


def ee_path_to_path(ee_path: ArrayLike, frame_id: str, stamp: Time | None = None,
                    yaw: ArrayLike | None = None) -> Path:
    """
    Build a ``nav_msgs/Path`` through end-effector positions.

    :param ee_path: positions (m), shape ``(n, 2)``; ``n`` may be 0 (an empty path).
    :param stamp: the stamp of the path and of every pose (default: zero).
    :param yaw: heading of the end-effector at every position (rad), shape ``(n,)``
        (default: 0); for the two-link arm it is ``theta1 + theta2``.
    """
    ee_path = np.asarray(ee_path, dtype=float).reshape(-1, 2)
    headings = np.zeros(len(ee_path)) if yaw is None else np.asarray(yaw, dtype=float)
    msg = Path()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.poses = [pose_stamped(xy, frame_id, msg.header.stamp, float(heading))
                 for xy, heading in zip(ee_path, headings)]
    return msg


def path_to_points(msg: Path) -> FloatArray:
    """
    Read the ``(x, y)`` (m) of every pose of a ``nav_msgs/Path``, shape ``(n, 2)``.

    :raises ValueError: when a pose has a non-finite field.
    """
    points = [pose_to_xy(pose.pose, f'path pose {i}') for i, pose in enumerate(msg.poses)]
    return np.array(points, dtype=float).reshape(-1, 2)


# --- joint states -----------------------------------------------------------------------------

def _column_order(names: Sequence[str], expected: Sequence[str], what: str) -> list[int]:
    """Return where each expected joint is in ``names``; refuse unknown, missing, duplicates."""
    names = list(names)
    duplicates = sorted({name for name in names if names.count(name) > 1})
    if duplicates:
        raise ValueError(f'{what} names joint(s) {duplicates} more than once')
    missing = [name for name in expected if name not in names]
    if missing:
        raise ValueError(f'{what} lacks joint(s) {missing} (it has {names}, '
                         f'expected {list(expected)})')
    return [names.index(name) for name in expected]


def joint_state_positions(msg: JointState, joint_names: Sequence[str],
                          signs: ArrayLike | None = None
                          ) -> tuple[FloatArray, FloatArray | None]:
    """
    Read the positions (and velocities, if given) of ``joint_names`` from a ``JointState``.

    Other joints in the message are ignored: a robot's joint_states may hold more joints.

    :param signs: +1 or -1 per joint (default all +1): the planner's angle is ``sign *`` the
        joint's position (a URDF joint whose axis is -Z turns the other way).
    :return: ``(q, qd)``: positions (rad) and velocities (rad/s, None when the message has
        none), both in the order of ``joint_names`` and the planner's sense of rotation.
    :raises ValueError: when a joint is missing or named twice, when the arrays do not match
        the names, or when a position of ours is NaN or infinite.
    """
    columns = _column_order(msg.name, joint_names, 'the joint state')
    position = np.asarray(msg.position, dtype=float)
    velocity = np.asarray(msg.velocity, dtype=float)
    if len(position) != len(msg.name):
        raise ValueError(f'the joint state has {len(msg.name)} names but {len(position)} '
                         f'positions')
    if len(velocity) not in (0, len(msg.name)):
        raise ValueError(f'the joint state has {len(msg.name)} names but {len(velocity)} '
                         f'velocities')
    q = position[columns]
    if not np.all(np.isfinite(q)):
        raise ValueError(f'the joint state has non-finite positions {q.tolist()}')
    qd = velocity[columns] if len(velocity) else None
    if signs is not None:
        sign = np.asarray(signs, dtype=float)
        q, qd = q * sign, (None if qd is None else qd * sign)
    return q, qd


def joint_state(joint_names: Sequence[str], q: ArrayLike, qd: ArrayLike | None = None,
                stamp: Time | None = None) -> JointState:
    """
    Build a ``sensor_msgs/JointState`` with positions (rad) and velocities (rad/s).

    :param stamp: the header stamp (default: zero).
    """
    msg = JointState()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.name = list(joint_names)
    msg.position = np.asarray(q, dtype=float).tolist()
    if qd is not None:
        msg.velocity = np.asarray(qd, dtype=float).tolist()
    return msg


# --- joint trajectories -----------------------------------------------------------------------

def trajectory_to_msg(trajectory: Trajectory, joint_names: Sequence[str], frame_id: str = '',
                      signs: ArrayLike | None = None, *,
                      serialized: bool = False) -> JointTrajectory | bytes:
    """
    Build the ``JointTrajectory`` command for a time-parameterised joint path.

    The message is one joint_trajectory_controller accepts: ``header.stamp`` zero (start on
    receipt), one point per waypoint with positions, velocities and accelerations sized like
    ``joint_names``, and strictly increasing ``time_from_start`` from 0. Times are rounded to
    the nanosecond; should two round to the same value, the later is moved 1 ns on.

    :param trajectory: the trajectory (s, rad, rad/s, rad/s^2).
    :param joint_names: the joints, in the order of the trajectory's columns.
    :param frame_id: written to ``header.frame_id``.
    :param signs: +1 or -1 per joint (default all +1): positions, velocities and
        accelerations are multiplied by them on the way to the arm (see
        :func:`joint_state_positions`).
    :param serialized: return the message's CDR bytes instead, which ``publish`` also takes
        (:func:`trajga_ros.ros.messages.cdr.trajectory_to_cdr`: 2 ms less for 161 points).
    :raises ValueError: when the columns do not match the names.
    """
    if serialized:
        return cdr.trajectory_to_cdr(trajectory, joint_names, frame_id, signs)
    sign = np.ones(len(joint_names)) if signs is None else np.asarray(signs, dtype=float)
    q = np.asarray(trajectory.q, dtype=float)
    if q.ndim != 2 or q.shape[1] != len(joint_names):
        raise ValueError(f'the trajectory has {q.shape[-1]} joints but {len(joint_names)} '
                         f'joint names were given')
    msg = JointTrajectory()
    msg.header.frame_id = frame_id
    msg.joint_names = list(joint_names)
    previous = -1
    for t, position, velocity, acceleration in zip(trajectory.t, q, trajectory.qd,
                                                   trajectory.qdd):
        nanoseconds = max(int(round(float(t) * _NS_PER_S)), previous + 1)
        previous = nanoseconds
        point = JointTrajectoryPoint()
        point.positions = (position * sign).tolist()
        point.velocities = (np.asarray(velocity, dtype=float) * sign).tolist()
        point.accelerations = (np.asarray(acceleration, dtype=float) * sign).tolist()
        point.time_from_start = duration_from_seconds(nanoseconds / _NS_PER_S)
        msg.points.append(point)
    return msg


def signed_trajectory(trajectory: Trajectory, signs: ArrayLike) -> Trajectory:
    """Return a trajectory in the arm's joint convention: every column times its sign."""
    sign = np.asarray(signs, dtype=float)
    return Trajectory(trajectory.t, trajectory.q * sign, trajectory.qd * sign,
                      trajectory.qdd * sign)


def trajectory_from_msg(msg: JointTrajectory,
                        joint_names: Sequence[str]) -> Trajectory:
    """
    Validate a ``JointTrajectory`` command and read it in the order of ``joint_names``.

    The checks are joint_trajectory_controller's, a little stricter: the names must be
    exactly ``joint_names`` (in any order, reordered here), every point has as many positions
    as names, velocities and accelerations are given for every point or for none (and
    accelerations only with velocities), every value is finite and ``time_from_start`` is
    non-negative and strictly increasing. A trajectory without points is valid: it stops the
    arm where it is.

    :raises ValueError: with the reason the trajectory is refused.
    """
    names = list(msg.joint_names)
    if not names:
        raise ValueError('the trajectory has no joint_names')
    unknown = [name for name in names if name not in joint_names]
    if unknown:
        raise ValueError(f'the trajectory names unknown joint(s) {unknown} (expected '
                         f'{list(joint_names)})')
    columns = _column_order(names, joint_names, 'the trajectory')
    dof = len(names)
    n = len(msg.points)
    if n == 0:
        return Trajectory(np.zeros(0), np.zeros((0, dof)))
    fields = {'positions': [], 'velocities': [], 'accelerations': []}
    times = np.empty(n)
    for i, point in enumerate(msg.points):
        for field, rows in fields.items():
            values = np.asarray(getattr(point, field), dtype=float)
            if len(values) not in ((dof,) if field == 'positions' else (0, dof)):
                raise ValueError(f'point {i} has {len(values)} {field} for {dof} joints')
            rows.append(values)
        effort = len(point.effort)
        if effort not in (0, dof):
            raise ValueError(f'point {i} has {effort} effort values for {dof} joints')
        times[i] = seconds_from_duration(point.time_from_start)
    arrays = {}
    for field, rows in fields.items():
        given = [len(row) > 0 for row in rows]
        if any(given) and not all(given):
            raise ValueError(f'{field} are given for some points but not for others')
        arrays[field] = np.array(rows)[:, columns] if all(given) else None
        if arrays[field] is not None and not np.all(np.isfinite(arrays[field])):
            bad = int(np.argmax(~np.all(np.isfinite(arrays[field]), axis=1)))
            raise ValueError(f'point {bad} has non-finite {field}')
    if arrays['accelerations'] is not None and arrays['velocities'] is None:
        raise ValueError('accelerations are given without velocities')
    if times[0] < 0.0:
        raise ValueError(f'time_from_start of point 0 is negative ({times[0]:g} s)')
    steps = np.diff(times)
    if np.any(steps <= 0.0):
        i = int(np.argmax(steps <= 0.0))
        raise ValueError(f'time_from_start is not strictly increasing: point {i} at '
                         f'{times[i]:.9f} s, point {i + 1} at {times[i + 1]:.9f} s')
    return Trajectory(times, arrays['positions'], arrays['velocities'],
                                 arrays['accelerations'])
