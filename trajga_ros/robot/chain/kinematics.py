"""
Forward kinematics of a chain (numpy reference): segment frames, joint axes, tip pose, spheres.

``F_{-1} = I`` (the planning frame), ``F_i = F_{i-1} P_i M_i(q_i)`` (:mod:`.model`), batched over
leading axes. Positions in metres, angles in radians, quaternions ``(qx, qy, qz, qw)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.robot.chain.model import ChainModel

FloatArray = NDArray[np.float64]


def segment_frames(model: ChainModel, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """
    Rotations ``(..., n + 1, 3, 3)`` and origins ``(..., n + 1, 3)`` (m) of every segment.

    Index 0 is the base (segment -1), index ``i + 1`` segment ``i``.
    """
    q = np.asarray(q, dtype=float)
    batch = q.shape[:-1]
    rotations = np.empty(batch + (model.dof + 1, 3, 3))
    origins = np.empty(batch + (model.dof + 1, 3))
    rotations[..., 0, :, :] = np.eye(3)
    origins[..., 0, :] = 0.0
    for i in range(model.dof):
        rotation, origin = _joint_frame(model, i, rotations[..., i, :, :], origins[..., i, :])
        value = q[..., i]
        axis = model.axes[i]
        if model.prismatic[i]:
            rotations[..., i + 1, :, :] = rotation
            origins[..., i + 1, :] = origin + (rotation @ axis) * value[..., None]
        else:
            rotations[..., i + 1, :, :] = rotation @ axis_rotation(axis, value)
            origins[..., i + 1, :] = origin
    return rotations, origins


def _joint_frame(model: ChainModel, i: int, rotation: FloatArray,
                 origin: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Joint ``i``'s frame before its motion: ``F_{i-1} P_i``."""
    offset = model.offsets[i]
    return rotation @ offset[:3, :3], origin + rotation @ offset[:3, 3]


def axis_rotation(axis: FloatArray, angle: FloatArray) -> FloatArray:
    """Rodrigues' formula over a batch of angles (rad): ``(..., 3, 3)``."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    angle = np.asarray(angle, dtype=float)[..., None, None]
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def joint_frames(model: ChainModel, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """
    World axes ``(..., n, 3)`` (unit) and origins ``(..., n, 3)`` (m) of the planned joints.

    The geometric Jacobian follows: for a revolute joint ``i`` the tip's velocity column is
    ``a_i x (p_tip - o_i)`` and its angular column ``a_i``; for a prismatic one ``a_i`` and 0.
    """
    rotations, origins = segment_frames(model, q)
    axes = np.empty(origins.shape[:-2] + (model.dof, 3))
    joint_origins = np.empty_like(axes)
    for i in range(model.dof):
        rotation, origin = _joint_frame(model, i, rotations[..., i, :, :], origins[..., i, :])
        axes[..., i, :] = rotation @ model.axes[i]
        joint_origins[..., i, :] = origin
    return axes, joint_origins


def tip_pose(model: ChainModel, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Position ``(..., 3)`` (m) and unit quaternion ``(..., 4)`` (x, y, z, w) of ``tip_link``."""
    rotations, origins = segment_frames(model, q)
    rotation = rotations[..., -1, :, :]
    position = origins[..., -1, :] + rotation @ model.tip[:3, 3]
    return position, quaternion(rotation @ model.tip[:3, :3])


def quaternion(rotation: FloatArray) -> FloatArray:
    """
    Convert rotation matrices ``(..., 3, 3)`` to unit quaternions ``(..., 4)`` (x, y, z, w >= 0).

    Shepperd's method: from the largest of ``w, x, y, z`` for accuracy.
    """
    m = np.asarray(rotation, dtype=float)
    trace = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    candidates = np.stack([1.0 + 2.0 * m[..., 0, 0] - trace, 1.0 + 2.0 * m[..., 1, 1] - trace,
                           1.0 + 2.0 * m[..., 2, 2] - trace, 1.0 + trace], axis=-1)
    pick = np.argmax(candidates, axis=-1)
    out = np.empty(m.shape[:-2] + (4,))
    s = np.sqrt(np.maximum(np.take_along_axis(candidates, pick[..., None], -1)[..., 0], 1e-300))
    x, y, z, w = (out[..., i] for i in range(4))
    cases = [
        (s / 2, (m[..., 0, 1] + m[..., 1, 0]) / (2 * s), (m[..., 0, 2] + m[..., 2, 0]) / (2 * s),
         (m[..., 2, 1] - m[..., 1, 2]) / (2 * s)),
        ((m[..., 0, 1] + m[..., 1, 0]) / (2 * s), s / 2, (m[..., 1, 2] + m[..., 2, 1]) / (2 * s),
         (m[..., 0, 2] - m[..., 2, 0]) / (2 * s)),
        ((m[..., 0, 2] + m[..., 2, 0]) / (2 * s), (m[..., 1, 2] + m[..., 2, 1]) / (2 * s), s / 2,
         (m[..., 1, 0] - m[..., 0, 1]) / (2 * s)),
        ((m[..., 2, 1] - m[..., 1, 2]) / (2 * s), (m[..., 0, 2] - m[..., 2, 0]) / (2 * s),
         (m[..., 1, 0] - m[..., 0, 1]) / (2 * s), s / 2),
    ]
    for k, (cx, cy, cz, cw) in enumerate(cases):
        chosen = pick == k
        x[chosen], y[chosen], z[chosen], w[chosen] = cx[chosen], cy[chosen], cz[chosen], \
            cw[chosen]
    out *= np.where(out[..., 3:] < 0, -1.0, 1.0)
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


def sphere_centers(rotations: FloatArray, origins: FloatArray, segments: NDArray[np.int64],
                   local: FloatArray) -> FloatArray:
    """
    World centres ``(..., s, 3)`` (m) of spheres given in their segments' frames.

    :param segments: ``(s,)`` segment index of each sphere (-1 = base).
    :param local: ``(s, 3)`` centres in those frames.
    """
    rotation = rotations[..., segments + 1, :, :]
    return origins[..., segments + 1, :] + np.einsum('...ij,...j->...i', rotation, local)
