"""
Playback of a joint trajectory the way ros2_controllers' joint_trajectory_controller samples it.

Between two points the controller interpolates each joint in time: linearly when the points have
positions only, with a cubic Hermite polynomial when both have velocities, and with a quintic
when both also have accelerations. Before the first point it interpolates from the state the arm
was in when the trajectory arrived; after the last point it holds the last position. Times are
seconds from the trajectory's start, positions radians; the quintic is
:func:`trajga_ros.fast.quintic.quintic_terms`. No ROS here: the fake arm node feeds it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.timing import Trajectory
from trajga_ros.fast.quintic import quintic_terms

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class JointSample:
    """
    The state of every joint at one instant.

    :ivar q: positions (rad), shape ``(dof,)``.
    :ivar qd: velocities (rad/s), shape ``(dof,)``.
    :ivar qdd: accelerations (rad/s^2), shape ``(dof,)``.
    """

    q: FloatArray
    qd: FloatArray
    qdd: FloatArray

    @classmethod
    def at_rest(cls, q: FloatArray) -> 'JointSample':
        """Return the state of an arm standing still at ``q`` (rad)."""
        q = np.array(q, dtype=float)
        return cls(q, np.zeros_like(q), np.zeros_like(q))


def interpolate(t0: float, q0: FloatArray, t1: float, q1: FloatArray, t: float, *,
                qd0: FloatArray | None = None, qd1: FloatArray | None = None,
                qdd0: FloatArray | None = None, qdd1: FloatArray | None = None) -> JointSample:
    """
    Sample the segment from point 0 at ``t0`` to point 1 at ``t1`` at time ``t`` (s).

    Linear without velocities, cubic Hermite with velocities at both ends, quintic with
    velocities and accelerations at both ends (joint_trajectory_controller's
    ``interpolate_between_points``). Outside ``[t0, t1]`` the time is clamped to the segment and
    the interpolation falls back to linear, as there.

    :return: positions (rad), velocities (rad/s) and accelerations (rad/s^2) at ``t``.
    """
    q0, q1 = np.asarray(q0, dtype=float), np.asarray(q1, dtype=float)
    span = float(t1 - t0)
    s = float(t - t0)
    has_velocity = qd0 is not None and qd1 is not None
    has_acceleration = has_velocity and qdd0 is not None and qdd1 is not None
    if s < 0.0 or s > span:
        s = min(max(s, 0.0), span)
        has_velocity = has_acceleration = False
    zero = np.zeros_like(q0)
    if span <= 0.0:
        return JointSample(q1.copy(), zero, zero.copy())
    if not has_velocity:
        slope = (q1 - q0) / span
        return JointSample(q0 + slope * s, slope, zero)
    v0, v1 = np.asarray(qd0, dtype=float), np.asarray(qd1, dtype=float)
    if not has_acceleration:
        c2 = (3.0 * (q1 - q0) - (2.0 * v0 + v1) * span) / span ** 2
        c3 = (2.0 * (q0 - q1) + (v0 + v1) * span) / span ** 3
        return JointSample(q0 + s * (v0 + s * (c2 + s * c3)),
                           v0 + s * (2.0 * c2 + 3.0 * s * c3),
                           2.0 * c2 + 6.0 * s * c3)
    a0, a1 = np.asarray(qdd0, dtype=float), np.asarray(qdd1, dtype=float)
    c2 = 0.5 * a0
    c3, c4, c5 = quintic_terms(q0, q1, v0, v1, a0, a1, span)
    return JointSample(q0 + s * (v0 + s * (c2 + s * (c3 + s * (c4 + s * c5)))),
                       v0 + s * (2.0 * c2 + s * (3.0 * c3 + s * (4.0 * c4 + s * 5.0 * c5))),
                       2.0 * c2 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5)))


class Playback:
    """
    A trajectory being played from the state the arm was in when it arrived.

    :param trajectory: the trajectory, with at least one point.
    :param before: the arm's state when the trajectory arrived.
    :param before_time: when that was, in seconds from the trajectory's start (0 for a
        trajectory that starts now, negative for one stamped to start in the future).
    """

    def __init__(self, trajectory: Trajectory, before: JointSample,
                 before_time: float = 0.0) -> None:
        if len(trajectory) == 0:
            raise ValueError('a trajectory to play needs at least one point')
        self.trajectory = trajectory
        self.before = before
        self.before_time = float(before_time)

    @property
    def duration(self) -> float:
        """Time from start (s) of the last point."""
        return self.trajectory.duration

    def sample(self, time: float) -> tuple[JointSample, bool]:
        """
        Sample the trajectory at ``time`` (s from its start).

        :return: the state, and whether the trajectory has played out (the arm then holds the
            last point at rest).
        """
        traj = self.trajectory
        if time < self.before_time:
            return JointSample.at_rest(self.before.q), False
        if time >= traj.t[-1]:
            return JointSample.at_rest(traj.q[-1]), True
        if time < traj.t[0]:
            first = self._point(0)
            return interpolate(self.before_time, self.before.q, traj.t[0], first['q'], time,
                               qd0=self.before.qd if traj.qd is not None else None,
                               qdd0=self.before.qdd if traj.qdd is not None else None,
                               qd1=first['qd'], qdd1=first['qdd']), False
        i = int(np.searchsorted(traj.t, time, side='right')) - 1
        a, b = self._point(i), self._point(i + 1)
        return interpolate(traj.t[i], a['q'], traj.t[i + 1], b['q'], time,
                           qd0=a['qd'], qd1=b['qd'], qdd0=a['qdd'], qdd1=b['qdd']), False

    def _point(self, i: int) -> dict[str, FloatArray | None]:
        traj = self.trajectory
        return {'q': traj.q[i],
                'qd': None if traj.qd is None else traj.qd[i],
                'qdd': None if traj.qdd is None else traj.qdd[i]}
