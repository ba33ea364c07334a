"""
Time parameterisation of a joint path under joint velocity and acceleration limits.

The geometric path is the natural C2 cubic spline through the joint waypoints; along it the
fastest rest-to-rest progress within ``max_velocity`` and ``max_acceleration`` (TOPP-RA's
problem, Pham & Pham 2018) comes from :mod:`trajga_ros.core.topp`. The trajectory is reported at
the waypoints themselves, so its positions are exactly the (collision-checked) path, with the
velocities and accelerations of the motion there.

A controller joins two points given with accelerations by the quintic through them
(joint_trajectory_controller; :func:`trajga_ros.control.playback.interpolate`). Where the
time-optimal acceleration jumps (from accelerating to cruising or braking), that quintic
overshoots the limit between the two points (by 25-37 % on the planner's paths, several times
the limit on coarse ones); so the intervals where it would exceed the limit by more than
:data:`PEAK_TOLERANCE` get lower acceleration limits, with their neighbours, and the progress is
computed again, a few rounds at most. This costs 0.02-2 % of the duration on the planner's paths
(3 % on a grid path with corners).

Everything after the checks runs compiled (:func:`trajga_ros.fast.timing_kernels.parameterise`,
0.1 ms for 161 waypoints) when the kernels are :func:`trajga_ros.fast.available`; the numpy and
Python code here and in :mod:`~trajga_ros.core.topp` is the reference (1-2 ms). On a rough
polyline (a sharp corner before the last waypoint) the two passes are run for a few dozen floors
on the last-but-one waypoint's speed (:func:`~trajga_ros.core.topp.rest_to_rest`): 1.6 ms
compiled, 55 ms for the reference, on a 7-joint random walk of 100 waypoints.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import ModuleType

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.core import validate
from trajga_ros.core.topp import LimitRows, spline_derivatives
from trajga_ros.fast.quintic import quintic_terms

FloatArray = NDArray[np.float64]

# Waypoints closer than this in joint space (rad) are merged: the spline needs distinct knots.
_MIN_SEPARATION = 1e-9
#: The controller's quintic between two points may exceed the acceleration limit by this much
#: (relative) before the intervals around it are slowed down, at most ``_ROUNDS - 1`` times.
PEAK_TOLERANCE = 0.005
_ROUNDS = 12
# Times per interval the quintic's acceleration is sampled at.
_SAMPLES = 9


@dataclass(frozen=True)
class Trajectory:
    """
    A joint trajectory sampled at its waypoints, columns in the controller's joint order.

    A planned one starts at ``t[0] = 0`` at rest and carries velocities and accelerations; one
    received from elsewhere (a ``JointTrajectory`` message) may start later and carry neither.

    :ivar t: time from start (s), shape ``(n,)``, strictly increasing, ``t[0] >= 0``.
    :ivar q: positions (rad), shape ``(n, dof)``.
    :ivar qd: velocities (rad/s), shape ``(n, dof)`` (a plan's: zero at both ends), or None
        when the points carry none.
    :ivar qdd: accelerations (rad/s^2), shape ``(n, dof)``, or None when the points carry none.
    """

    t: FloatArray
    q: FloatArray
    qd: FloatArray | None = None
    qdd: FloatArray | None = None

    def __len__(self) -> int:
        return len(self.t)

    @property
    def duration(self) -> float:
        """Time from start (s) of the last point; 0 for a trajectory without points."""
        return float(self.t[-1]) if len(self.t) else 0.0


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
                      max_acceleration: ArrayLike, *, compiled: bool | None = None
                      ) -> Trajectory:
    """
    Fastest trajectory along the spline through ``q_path`` within the joint limits.

    :param q_path: joint waypoints (rad), shape ``(n, dof)``.
    :param max_velocity: per-joint velocity limit (rad/s), scalar or ``(dof,)``.
    :param max_acceleration: per-joint acceleration limit (rad/s^2), scalar or ``(dof,)``.
    :param compiled: False: the reference; otherwise (default None) the compiled kernels when
        they are available.
    :return: the trajectory at the (de-duplicated) waypoints, from rest to rest (a path of two
        waypoints, a straight joint motion, gets seven more on its segment: rest to rest needs
        one interior point at least); a single point at ``t = 0`` when the path has no length.
    :raises ValueError: on non-finite waypoints or limits that are not positive.
    """
    q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
    dof = q_path.shape[1]
    vmax = per_joint_limits(max_velocity, dof, 'max_velocity')
    amax = per_joint_limits(max_acceleration, dof, 'max_acceleration')
    if len(q_path) == 0 or not np.all(np.isfinite(q_path)):
        raise ValueError('the joint path must be a non-empty array of finite angles')
    steps = np.linalg.norm(np.diff(q_path, axis=0), axis=1)
    q_path = q_path[np.concatenate([[True], steps > _MIN_SEPARATION])]
    if len(q_path) < 2:
        zero = np.zeros((1, dof))
        return Trajectory(np.zeros(1), q_path[:1].copy(), zero, zero.copy())
    if len(q_path) == 2:
        q_path = q_path[0] + np.linspace(0.0, 1.0, 9)[:, None] * (q_path[1] - q_path[0])
    kernels = _kernels() if compiled is None or compiled else None
    if kernels is not None:
        t, qd, qdd = kernels.parameterise(q_path, vmax, amax, PEAK_TOLERANCE, _ROUNDS, _SAMPLES)
        return Trajectory(t, q_path.copy(), qd, qdd)
    ds = np.linalg.norm(np.diff(q_path, axis=0), axis=1)
    dq, ddq = spline_derivatives(q_path, ds)
    rows = LimitRows(dq, ddq, ds, vmax, amax)
    scale = np.ones(len(ds))
    for _ in range(_ROUNDS):
        trajectory = _sample(q_path, dq, ddq, ds, rows.fastest_progress(scale))
        peak = quintic_peak_acceleration(trajectory, amax, _SAMPLES)
        if peak.max() <= 1.0 + PEAK_TOLERANCE:
            break
        # Slow down where the controller's quintic would overshoot, and on both sides: the
        # overshoot comes from the jump of the acceleration at the interval's ends.
        factor = np.where(peak > 1.0 + PEAK_TOLERANCE, 1.0 / np.maximum(peak, 1.0), 1.0)
        factor[1:] = np.minimum(factor[1:], factor[:-1])
        factor[:-1] = np.minimum(factor[:-1], factor[1:])
        scale *= factor
    return trajectory


def _sample(q: FloatArray, dq: FloatArray, ddq: FloatArray, ds: FloatArray,
            x: FloatArray) -> Trajectory:
    """
    Build the trajectory at the knots from the squared path speeds ``x``.

    ``t`` from ``dt = 2 ds / (sd[i] + sd[i+1])`` (``u`` constant on each interval), ``qd = q'
    sd``, ``qdd = q'' x + q' u`` with, at an interior knot, ``u`` the mean of the controls of
    its two intervals: the acceleration jumps there, and the mean is within the limits when
    both sides are and is what a quintic between the points follows most closely.
    """
    u = (x[1:] - x[:-1]) / (2.0 * ds)
    sd = np.sqrt(x)
    dt = 2.0 * ds / np.maximum(sd[:-1] + sd[1:], 1e-12)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    u_at = np.concatenate([u[:1], 0.5 * (u[:-1] + u[1:]), u[-1:]])
    qd = dq * sd[:, None]
    qdd = ddq * x[:, None] + dq * u_at[:, None]
    qd[0] = 0.0
    qd[-1] = 0.0
    return Trajectory(t, q.copy(), qd, qdd)


def quintic_peak_acceleration(trajectory: Trajectory, max_acceleration: FloatArray,
                              samples: int = 9) -> FloatArray:
    """
    Largest ``|qdd| / max_acceleration`` of each interval under the controller's interpolation.

    joint_trajectory_controller (and the fake arm, :func:`trajga_ros.control.playback.interpolate`)
    joins two points with positions, velocities and accelerations by the quintic through them;
    its acceleration is ``a0 + 6 c3 s + 12 c4 s^2 + 20 c5 s^3``, sampled here at ``samples``
    times per interval.

    :return: shape ``(n - 1,)``, 1 at the limit.
    """
    t, q, qd, qdd = trajectory.t, trajectory.q, trajectory.qd, trajectory.qdd
    h = np.diff(t)[:, None, None]
    s = np.linspace(0.0, 1.0, samples)[None, :, None] * h
    dq = (q[1:] - q[:-1])[:, None]
    v0, v1, a0, a1 = qd[:-1, None], qd[1:, None], qdd[:-1, None], qdd[1:, None]
    c3, c4, c5 = quintic_terms(0.0, dq, v0, v1, a0, a1, h)
    acceleration = a0 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5))
    return np.max(np.abs(acceleration) / max_acceleration, axis=(1, 2))


def _kernels() -> ModuleType | None:
    """Return :mod:`trajga_ros.fast.timing_kernels` when the compiled kernels are available."""
    from trajga_ros import fast
    if not fast.available():
        return None
    from trajga_ros.fast import timing_kernels
    return timing_kernels
