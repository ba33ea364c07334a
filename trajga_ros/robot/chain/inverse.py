"""
Numerical inverse kinematics of a serial chain: damped least squares from many starts.

For a :class:`~trajga_ros.robot.PoseGoal` the tip's error ``e = (p* - p, w * phi)`` (position,
and ``phi`` the rotation vector of ``R* R^T`` unless the goal is position only; ``w`` =
:data:`ORIENTATION_WEIGHT` m/rad) is driven to zero by Levenberg-Marquardt steps
(Wampler 1986, Nakamura & Hanafusa 1986):

    dq = J^T (J J^T + lambda^2 I)^-1 e,

with the geometric Jacobian ``J`` built from the world frames of the joints
(``robot.joint_frames(q)``): a revolute joint about unit axis ``a`` through origin ``o``
contributes ``(a x (p - o), a)``, a prismatic one ``(a, 0)``. Each step is capped at
:data:`MAX_STEP` and the configuration clipped to the joint limits (a projection onto the box).
Every start (the seeds given, then configurations drawn uniformly within the limits from
``rng``) runs in one vectorised batch; the converged configurations are returned, those closer
than ``distinct`` in joint space to one already kept dropped. For a planar chain (every joint
about the z axis) only the planar part of the goal counts: ``x, y`` and the rotation about z.

The robot must offer ``joint_frames(q) -> (axes, origins)`` (``(..., n, 3)`` each, world frame,
m) and ``tip_pose(q) -> (position (..., 3), quaternion (..., 4) as x, y, z, w)``; a boolean
``prismatic`` ``(n,)`` attribute (of the robot, or of its ``model``) marks prismatic joints
(all revolute without it).
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.robot.protocol import InverseResult, PoseGoal

FloatArray = NDArray[np.float64]

#: Metres per radian of orientation error in the least-squares error.
ORIENTATION_WEIGHT = 0.5
#: Largest joint step of one iteration (rad or m, the L2 norm over the joints).
MAX_STEP = 0.4
#: Damping ``lambda`` (m).
DAMPING = 0.02
#: Joints without finite limits are drawn in ``[-pi, pi]`` (rad).
UNBOUNDED_SPAN = np.pi


def quaternion_multiply(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Hamilton product ``a b`` of quaternions ``(..., 4)`` as ``(x, y, z, w)``."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def rotation_error(goal: ArrayLike, current: ArrayLike) -> FloatArray:
    """
    Rotation vector (rad) of ``q_goal q_current^-1``: the world-frame rotation still to make.

    ``phi = 2 atan2(|v|, w) v / |v|`` with ``(v, w)`` the error quaternion taken with ``w >= 0``
    (the shorter way round), shape ``(..., 3)``.
    """
    current = np.asarray(current, dtype=float)
    conjugate = current * np.array([-1.0, -1.0, -1.0, 1.0])
    error = quaternion_multiply(np.broadcast_to(goal, current.shape), conjugate)
    error = np.where(error[..., 3:] < 0.0, -error, error)
    v = error[..., :3]
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(norm, error[..., 3:])
    return np.where(norm > 1e-12, v * angle / np.maximum(norm, 1e-300), 2.0 * v)


def geometric_jacobian(axes: FloatArray, origins: FloatArray, tip: FloatArray,
                       prismatic: NDArray[np.bool_]) -> FloatArray:
    """
    Geometric Jacobian ``(..., 6, n)`` of the tip: linear rows first, then angular.

    :param axes: unit joint axes ``(..., n, 3)`` in the world frame.
    :param origins: points on the axes ``(..., n, 3)`` (m).
    :param tip: tip positions ``(..., 3)`` (m).
    :param prismatic: ``(n,)``, True for a prismatic joint.
    """
    linear = np.cross(axes, tip[..., None, :] - origins)
    linear = np.where(prismatic[:, None], axes, linear)
    angular = np.where(prismatic[:, None], 0.0, axes)
    return np.swapaxes(np.concatenate([linear, angular], axis=-1), -1, -2)


def _box(robot: object) -> tuple[FloatArray, FloatArray]:
    limits = np.asarray(robot.joint_limits, dtype=float)
    lower = np.where(np.isfinite(limits[:, 0]), limits[:, 0], -UNBOUNDED_SPAN)
    upper = np.where(np.isfinite(limits[:, 1]), limits[:, 1], UNBOUNDED_SPAN)
    return lower, upper


def _errors(robot: object, goal: PoseGoal, q: FloatArray, planar: bool
            ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """Error vectors ``(s, r)``, position and angle errors ``(s,)``, tip positions ``(s, 3)``."""
    tip, quaternion = robot.tip_pose(q)
    target = np.asarray(goal.position, dtype=float)
    dp = target - tip
    if planar:
        dp = dp[..., :2]
    parts = [dp]
    angle = np.zeros(len(q))
    if goal.orientation is not None:
        phi = rotation_error(np.asarray(goal.orientation, dtype=float), quaternion)
        if planar:
            phi = phi[..., 2:]
        angle = np.linalg.norm(phi, axis=-1)
        parts.append(ORIENTATION_WEIGHT * phi)
    return np.concatenate(parts, axis=-1), np.linalg.norm(dp, axis=-1), angle, tip


def _rows(goal: PoseGoal, planar: bool) -> list[int]:
    rows = [0, 1] if planar else [0, 1, 2]
    if goal.orientation is not None:
        rows += [5] if planar else [3, 4, 5]
    return rows


def solve(robot: object, goal: PoseGoal, seeds: ArrayLike | None = None, count: int = 4,
          rng: np.random.Generator | None = None, *, starts: int = 32,
          iterations: int = 150, distinct: float = 0.1, deadline: float | None = None,
          clock: Callable[[], float] = time.perf_counter) -> InverseResult:
    """
    Joint configurations that put ``robot``'s tip at ``goal`` (module docstring).

    :param robot: a chain with ``joint_limits``, ``joint_frames`` and ``tip_pose``.
    :param goal: the tip pose (m; quaternion x, y, z, w or None) and its tolerances (m, rad).
    :param seeds: configurations ``(s, n)`` tried first (rad or m).
    :param count: most configurations returned.
    :param rng: source of the random starts (default: seeded with 0, so deterministic).
    :param starts: random starts besides the seeds.
    :param iterations: least-squares iterations of every start.
    :param distinct: least joint-space distance (L2, rad) between two configurations returned.
    :param deadline: ``clock()`` value (s) after which no iteration starts (the configurations
        converged by then are returned); None: no deadline.
    :param clock: the clock of ``deadline`` (s).
    :return: up to ``count`` configurations inside the limits, seeds' solutions first; when none
        converged, ``position_error`` and ``angle_error`` of the attempt closest to the goal.
    :raises ValueError: on a goal position that is not 3 finite numbers or a bad quaternion.
    """
    position = np.asarray(goal.position, dtype=float)
    if position.shape != (3,) or not np.all(np.isfinite(position)):
        raise ValueError(f'a goal position is 3 finite numbers (m), got {goal.position!r}')
    if goal.orientation is not None:
        quaternion = np.asarray(goal.orientation, dtype=float)
        if quaternion.shape != (4,) or not np.all(np.isfinite(quaternion)) \
                or abs(np.linalg.norm(quaternion) - 1.0) > 1e-3:
            raise ValueError(f'a goal orientation is a unit quaternion (x, y, z, w), got '
                             f'{goal.orientation!r}')
        goal = PoseGoal(position, quaternion / np.linalg.norm(quaternion), goal.tolerance,
                        goal.angle_tolerance)
    rng = rng if rng is not None else np.random.default_rng(0)
    lower, upper = _box(robot)
    n = len(lower)
    prismatic = getattr(robot, 'prismatic', None)
    if prismatic is None:
        # A ChainRobot keeps the joint kinds on its kinematic model.
        prismatic = getattr(getattr(robot, 'model', None), 'prismatic', np.zeros(n, dtype=bool))
    prismatic = np.asarray(prismatic, dtype=bool).reshape(n)
    given = np.zeros((0, n)) if seeds is None else np.asarray(seeds, dtype=float).reshape(-1, n)
    q = np.concatenate([given, lower + rng.random((starts, n)) * (upper - lower)])
    q = np.clip(q, lower, upper)
    axes, _ = robot.joint_frames(q[:1])
    planar = bool(not prismatic.any() and np.all(np.abs(axes[..., 2]) > 1.0 - 1e-9))
    rows = _rows(goal, planar)
    eye = np.eye(len(rows))
    done = np.zeros(len(q), dtype=bool)
    best_position, best_angle = np.inf, np.inf
    for _ in range(iterations + 1):
        error, dp, angle, tip = _errors(robot, goal, q, planar)
        reached = (dp <= goal.tolerance) & (angle <= goal.angle_tolerance)
        done |= reached
        closest = np.argmin(dp + angle * ORIENTATION_WEIGHT)
        if dp[closest] + ORIENTATION_WEIGHT * angle[closest] \
                < best_position + ORIENTATION_WEIGHT * best_angle:
            best_position, best_angle = float(dp[closest]), float(angle[closest])
        if done.all() or done.sum() >= count + len(given) \
                or (deadline is not None and clock() > deadline):
            break
        active = ~done
        axes, origins = robot.joint_frames(q[active])
        jacobian = geometric_jacobian(axes, origins, tip[active], prismatic)
        if goal.orientation is not None:
            jacobian[..., 3:, :] *= ORIENTATION_WEIGHT
        jacobian = jacobian[..., rows, :]
        gram = jacobian @ np.swapaxes(jacobian, -1, -2) + DAMPING ** 2 * eye
        step = np.swapaxes(jacobian, -1, -2) @ np.linalg.solve(gram, error[active][..., None])
        step = step[..., 0]
        norm = np.linalg.norm(step, axis=-1, keepdims=True)
        step *= np.minimum(1.0, MAX_STEP / np.maximum(norm, 1e-300))
        q[active] = np.clip(q[active] + step, lower, upper)
    kept: list[FloatArray] = []
    for candidate in q[done]:
        if len(kept) >= count:
            break
        if all(np.linalg.norm(candidate - other) > distinct for other in kept):
            kept.append(candidate)
    if kept:
        return InverseResult(np.array(kept), 0.0, 0.0)
    return InverseResult(np.zeros((0, n)), best_position, best_angle)
