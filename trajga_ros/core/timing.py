"""
Time parameterisation of a joint path under joint velocity and acceleration limits.

The geometric path is the C2 cubic spline through the joint waypoints, parameterised by the
cumulative joint-space distance; TOPP-RA (Pham & Pham 2018, the ``toppra`` package) finds the
fastest progress along it that keeps every joint within ``max_velocity`` and
``max_acceleration``, starting and ending at rest. The trajectory is reported at the waypoints
themselves, so its positions are exactly the (collision-checked) path.
"""

from __future__ import annotations

from dataclasses import dataclass
import logging

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.core import validate

FloatArray = NDArray[np.float64]

# Waypoints closer than this in joint space (rad) are merged: the spline needs distinct knots.
_MIN_SEPARATION = 1e-9


@dataclass(frozen=True)
class Trajectory:
    """
    A joint trajectory sampled at its waypoints.

    :ivar t: time from start (s), shape ``(n,)``, strictly increasing, ``t[0] = 0``.
    :ivar q: positions (rad), shape ``(n, dof)``.
    :ivar qd: velocities (rad/s), shape ``(n, dof)``; zero at both ends.
    :ivar qdd: accelerations (rad/s^2), shape ``(n, dof)``.
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray

    @property
    def duration(self) -> float:
        """Time (s) from the first to the last point."""
        return float(self.t[-1])


def per_joint_limits(limits: ArrayLike, dof: int, name: str) -> FloatArray:
    """
    Check a positive limit given for all joints at once or per joint (:func:`validate.per_joint`).

    :param limits: a number, a one-element array (for all joints) or ``dof`` numbers.
    :param name: the field's name, for the message.
    :return: the limits, shape ``(dof,)``.
    :raises validate.FieldError: when one is not a finite number > 0.
    """
    if isinstance(limits, (list, tuple, np.ndarray)) and np.size(limits) == 1 and dof != 1:
        limits = np.ravel(limits)[0]
    return validate.per_joint(limits, name, dof)


def time_parameterise(q_path: ArrayLike, max_velocity: ArrayLike,
                      max_acceleration: ArrayLike) -> Trajectory:
    """
    Fastest trajectory along the spline through ``q_path`` within the joint limits.

    :param q_path: joint waypoints (rad), shape ``(n, dof)``.
    :param max_velocity: per-joint velocity limit (rad/s), scalar or ``(dof,)``.
    :param max_acceleration: per-joint acceleration limit (rad/s^2), scalar or ``(dof,)``.
    :return: the trajectory at the (de-duplicated) waypoints; a single point at ``t = 0`` when
        the path has no length.
    :raises ValueError: on non-finite waypoints or limits that are not positive.
    """
    q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
    dof = q_path.shape[1]
    vmax = per_joint_limits(max_velocity, dof, 'max_velocity')
    amax = per_joint_limits(max_acceleration, dof, 'max_acceleration')
    if len(q_path) == 0 or not np.all(np.isfinite(q_path)):
        raise ValueError('the joint path must be a non-empty array of finite angles')
    steps = np.linalg.norm(np.diff(q_path, axis=0), axis=1)
    keep = np.concatenate([[True], steps > _MIN_SEPARATION])
    q_path = q_path[keep]
    if len(q_path) < 2:
        zero = np.zeros((1, dof))
        return Trajectory(np.zeros(1), q_path[:1].copy(), zero, zero.copy())

    import toppra
    import toppra.algorithm
    import toppra.constraint

    toppra.setup_logging('WARNING')
    logging.getLogger('toppra').setLevel(logging.WARNING)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q_path, axis=0), axis=1))])
    path = toppra.SplineInterpolator(s, q_path, bc_type='natural')
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.stack([-vmax, vmax], axis=1)),
        toppra.constraint.JointAccelerationConstraint(np.stack([-amax, amax], axis=1)),
    ]
    instance = toppra.algorithm.TOPPRA(constraints, path, gridpoints=s,
                                       parametrizer='ParametrizeConstAccel')
    sd = instance.compute_parameterization(0.0, 0.0)[1]
    if sd is None or not np.all(np.isfinite(sd)):
        raise ValueError('toppra found no feasible time parameterisation for this path')
    sd = np.maximum(np.asarray(sd, dtype=float), 0.0)
    sd_squared = sd * sd
    ds = np.diff(s)
    dt = 2.0 * ds / np.maximum(sd[:-1] + sd[1:], 1e-12)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    sdd_interval = (sd_squared[1:] - sd_squared[:-1]) / (2.0 * ds)
    sdd = np.concatenate([sdd_interval, sdd_interval[-1:]])
    dq = path(s, 1)
    ddq = path(s, 2)
    q = path(s, 0)
    q[0], q[-1] = q_path[0], q_path[-1]
    qd = dq * sd[:, None]
    qdd = ddq * sd_squared[:, None] + dq * sdd[:, None]
    qd[0] = 0.0
    qd[-1] = 0.0
    return Trajectory(t, q, qd, qdd)
