"""
The trajectory command and the planned path serialised directly: CDR bytes for ``publish``.

Building a ``trajectory_msgs/JointTrajectory`` of 161 points as Python message objects, then
serialising it, costs about 2 ms (each point's fields are checked one by one), a
``nav_msgs/Path`` of 161 poses 3 ms; the planner's latency budget between a plan's end and its
publication is a few. rclpy's ``publish`` also takes the serialised bytes, so
:func:`trajectory_to_cdr` and :func:`path_to_cdr` write them straight from the arrays: the
standard CDR encoding (OMG DDS-XTypes 1.3, section 7.4.3: XCDR version 1, little endian, behind
the 4-byte encapsulation header ``00 01 00 00``), each primitive aligned to its size from the
first byte after the header, a string as its length with the terminating NUL, its bytes and the
NUL, a sequence as its length and its elements.

The encoding is checked once per process against the middleware's own
(:func:`trajga_ros.ros.messages.cdr_check.serialisation_matches`: the bytes of samples deserialise,
with the middleware's type support, to exactly the messages of
:mod:`trajga_ros.ros.messages.conversions`); when it does not match, callers publish the messages
instead.
"""

from __future__ import annotations

from collections.abc import Sequence
import functools
import struct
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from trajga_ros.core.timing import Trajectory

_NS_PER_S = 1_000_000_000
_HEADER = b'\x00\x01\x00\x00'


def _pad(offset: int, size: int) -> int:
    """Return the padding that aligns ``offset`` to ``size`` bytes."""
    return -offset % size


@functools.lru_cache(maxsize=8)
def _point_dtype(offset: int, dof: int) -> tuple[np.dtype, int]:
    """
    Return the record of one JointTrajectoryPoint starting at ``offset`` (mod 8), and its end.

    Fields: positions, velocities, accelerations (length, padding to 8, ``dof`` doubles each),
    effort (length 0), time_from_start (int32 sec, uint32 nanosec); padding bytes stay zero.
    """
    names, formats, offsets = [], [], []
    at = offset

    def field(name: str, dtype: object, size: int) -> None:
        nonlocal at
        at += _pad(at, 8 if size >= 8 else 4)
        names.append(name)
        formats.append(dtype)
        offsets.append(at - offset)
        at += size

    for name in ('positions', 'velocities', 'accelerations'):
        field(f'{name}_length', '<u4', 4)
        field(name, ('<f8', (dof,)), 8 * dof)
    field('effort_length', '<u4', 4)
    field('sec', '<i4', 4)
    field('nanosec', '<u4', 4)
    record = np.dtype({'names': names, 'formats': formats, 'offsets': offsets,
                       'itemsize': at - offset})
    return record, at % 8


def _string(text: str, offset: int) -> bytes:
    """Encode a CDR string at ``offset``: padding to 4, length with the NUL, bytes, NUL."""
    data = text.encode('utf-8') + b'\x00'
    return b'\x00' * _pad(offset, 4) + struct.pack('<I', len(data)) + data


def trajectory_to_cdr(trajectory: Trajectory, joint_names: Sequence[str], frame_id: str = '',
                      signs: ArrayLike | None = None) -> bytes:
    """
    Serialise the ``JointTrajectory`` that :func:`conversions.trajectory_to_msg` would build.

    Same content: ``header.stamp`` zero, ``frame_id``, the joint names, one point per waypoint
    (positions, velocities, accelerations times ``signs``, no effort) and ``time_from_start``
    rounded to the nanosecond, a later point moved 1 ns on should two round to the same value.

    :raises ValueError: when the columns do not match the names.
    """
    names = list(joint_names)
    dof = len(names)
    q = np.asarray(trajectory.q, dtype=float)
    if q.ndim != 2 or q.shape[1] != dof or dof == 0:
        raise ValueError(f'the trajectory has {q.shape[-1]} joints but {dof} joint names '
                         f'were given')
    sign = np.ones(dof) if signs is None else np.asarray(signs, dtype=float)
    t = np.asarray(trajectory.t, dtype=float)
    if not np.all(np.isfinite(t)):
        raise ValueError('a duration must be finite')
    index = np.arange(len(t))
    nanoseconds = np.maximum.accumulate(np.rint(t * _NS_PER_S).astype(np.int64) - index) + index
    seconds, remainder = np.divmod(nanoseconds, _NS_PER_S)
    chunks = [struct.pack('<iI', 0, 0)]  # header.stamp
    size = 8
    chunks.append(_string(frame_id, size))
    size += len(chunks[-1])
    chunks.append(b'\x00' * _pad(size, 4) + struct.pack('<I', dof))
    size += len(chunks[-1])
    for name in names:
        chunks.append(_string(name, size))
        size += len(chunks[-1])
    chunks.append(b'\x00' * _pad(size, 4) + struct.pack('<I', len(t)))
    size += len(chunks[-1])
    columns = {'positions': q * sign, 'velocities': np.asarray(trajectory.qd) * sign,
               'accelerations': np.asarray(trajectory.qdd) * sign, 'sec': seconds,
               'nanosec': remainder}
    first, offset = 0, size % 8
    while first < len(t):  # the first point's record may differ from the others' (alignment)
        record, after = _point_dtype(offset, dof)
        last = first + 1 if after != offset else len(t)
        points = np.zeros(last - first, dtype=record)
        for name in ('positions', 'velocities', 'accelerations'):
            points[f'{name}_length'] = dof
        for name, values in columns.items():
            points[name] = values[first:last]
        chunks.append(points.tobytes())
        first, offset = last, after
    return _HEADER + b''.join(chunks)


def _header(stamp: Any, frame_id: str) -> tuple[bytes, int]:
    """Encode a std_msgs/Header at offset 0: its bytes and the offset after them."""
    data = struct.pack('<iI', stamp.sec, stamp.nanosec) if stamp is not None else \
        struct.pack('<iI', 0, 0)
    data += _string(frame_id, len(data))
    return data, len(data)


@functools.lru_cache(maxsize=8)
def _pose_dtype(offset: int, frame_bytes: int) -> tuple[np.dtype, int]:
    """Return the record of one PoseStamped at ``offset`` (mod 8) whose frame_id has this size."""
    start = offset + _pad(offset, 4)
    text = start + 12  # after sec, nanosec and the string's length
    position = text + frame_bytes + _pad(text + frame_bytes, 8)
    record = np.dtype({'names': ['sec', 'nanosec', 'length', 'frame_id', 'pose'],
                       'formats': ['<i4', '<u4', '<u4', f'S{frame_bytes}', ('<f8', (7,))],
                       'offsets': [start - offset, start + 4 - offset, start + 8 - offset,
                                   text - offset, position - offset],
                       'itemsize': position + 56 - offset})
    return record, (position + 56) % 8


def path_to_cdr(ee_path: ArrayLike, frame_id: str, stamp: Any = None,
                yaw: ArrayLike | None = None) -> bytes:
    """
    Serialise the ``nav_msgs/Path`` that :func:`conversions.ee_path_to_path` would build.

    :param ee_path: positions (m), shape ``(n, 2)``; ``stamp``: of the path and every pose
        (default zero); ``yaw``: heading at every position (rad), default 0.
    """
    xy = np.asarray(ee_path, dtype=float).reshape(-1, 2)
    headings = np.zeros(len(xy)) if yaw is None else np.asarray(yaw, dtype=float)
    pose = np.zeros((len(xy), 7))
    pose[:, :2] = xy
    pose[:, 5] = np.sin(0.5 * headings)
    pose[:, 6] = np.cos(0.5 * headings)
    return poses_to_cdr(pose, frame_id, stamp)


def poses_to_cdr(poses7: ArrayLike, frame_id: str, stamp: Any = None) -> bytes:
    """
    Serialise a ``nav_msgs/Path`` through poses ``(x, y, z, qx, qy, qz, qw)`` (m, quaternions).

    What :func:`trajga_ros.ros.messages.tip_path.tip_path_to_path` builds for a serial arm's
    tip (and :func:`path_to_cdr` for the planar arm's).

    :param poses7: shape ``(n, 7)``; ``stamp``: of the path and every pose (default zero).
    """
    pose = np.asarray(poses7, dtype=float).reshape(-1, 7)
    head, size = _header(stamp, frame_id)
    count = struct.pack('<I', len(pose))
    chunks = [head, b'\x00' * _pad(size, 4), count]
    size += _pad(size, 4) + 4
    name = frame_id.encode('utf-8') + b'\x00'
    if len(pose):
        first, offset = 0, size % 8
        while first < len(pose):
            record, after = _pose_dtype(offset, len(name))
            last = first + 1 if after != offset else len(pose)
            poses = np.zeros(last - first, dtype=record)
            if stamp is not None:
                poses['sec'], poses['nanosec'] = stamp.sec, stamp.nanosec
            poses['length'] = len(name)
            poses['frame_id'] = name
            poses['pose'] = pose[first:last]
            chunks.append(poses.tobytes())
            first, offset = last, after
    return _HEADER + b''.join(chunks)
