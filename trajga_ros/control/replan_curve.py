"""
The executing trajectory as the controller interpolates it, and the check of what remains.

joint_trajectory_controller (and the fake arm, :mod:`trajga_ros.control.playback`) moves between
two points of a trajectory that carry positions, velocities and accelerations along a quintic
in time. :class:`ControllerCurve` samples those quintics densely enough that the polyline
through the samples stays within ``margin`` metres of the curve for every point of the arm:
over a sub-interval of ``h`` seconds a joint strays from its chord by at most
``h^2 / 8 max|q_j''|`` (rad), and a point of the arm moves by at most
``(L1 + L2) |d1| + L2 |d2|`` (m) when the joints move by ``d1, d2``; the largest ``|q_j''|`` of
a quintic segment is found exactly (its acceleration is a cubic). The samples are also at most
:data:`MAX_STEP` rad apart, which keeps the continuous certificate tight.

:func:`check_remainder` certifies the part still ahead of the arm, from its current joint
state to the end, against a scene: the configuration now (within the clearance: *touching*)
and every interval of the polyline with
:func:`~trajga_ros.robot.two_link.collision.interval_safety_axis_first`, the clearance plus
``margin``.
:func:`locate` finds where on the curve the arm is. Pure numpy: unit-tested without a graph.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.core.timing import Trajectory
from trajga_ros.fast.quintic import quintic_terms
from trajga_ros.robot.two_link.collision import in_collision, interval_safety_axis_first, Scene

FloatArray = NDArray[np.float64]

#: Largest distance (m) from the controller's curve to the polyline through its samples.
CHORD_MARGIN = 2e-4
#: Largest joint step (rad) between two samples.
MAX_STEP = 0.02
#: Halvings of an interval the certificate cannot certify at first (see collision.py).
SUBDIVISIONS = 3
#: Samples within this distance (rad) of the nearest one count as equally near: the earliest
#: of them is where the arm is (a path that comes back near itself is not skipped).
LOCATE_SLACK = 1e-3
#: The tracking error is measured to the polyline's segments within this many samples of the
#: located one (the controller curve's dense samples: a short stretch of the motion).
LOCATE_WINDOW = 3


def quintic_coefficients(trajectory: Trajectory) -> FloatArray:
    """
    Coefficients of the quintic of every segment (joint_trajectory_controller's).

    ``q(s) = sum_k c_k s^k`` for ``s`` in ``[0, T]`` seconds from the segment's start.

    :return: shape ``(6, segments, dof)``.
    """
    t, q = np.asarray(trajectory.t, float), np.asarray(trajectory.q, float)
    qd, qdd = np.asarray(trajectory.qd, float), np.asarray(trajectory.qdd, float)
    span = np.diff(t)[:, None]
    q0, q1, v0, v1, a0, a1 = q[:-1], q[1:], qd[:-1], qd[1:], qdd[:-1], qdd[1:]
    c3, c4, c5 = quintic_terms(q0, q1, v0, v1, a0, a1, span)
    return np.stack([q0, v0, 0.5 * a0, c3, c4, c5])


def evaluate(c: FloatArray, s: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """
    Position, velocity and acceleration of quintics at local times.

    :param c: coefficients, shape ``(6, n, dof)`` (one quintic per row).
    :param s: local times (s), shape ``(n,)``.
    """
    s = np.asarray(s, float)[:, None]
    q = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))))
    qd = c[1] + s * (2 * c[2] + s * (3 * c[3] + s * (4 * c[4] + s * 5 * c[5])))
    qdd = 2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5]))
    return q, qd, qdd


def peak_acceleration(c: FloatArray, span: FloatArray) -> FloatArray:
    """
    Largest ``|q''|`` of every segment's quintic over ``[0, T]``, exactly.

    ``q''`` is a cubic: its extremes are at the ends or where ``q''' = 6 c3 + 24 c4 s +
    60 c5 s^2`` vanishes.

    :param span: segment durations (s), shape ``(n,)``.
    :return: shape ``(n, dof)``.
    """
    span = np.asarray(span, float)[:, None]

    def acc(s: FloatArray) -> FloatArray:
        return np.abs(2 * c[2] + s * (6 * c[3] + s * (12 * c[4] + s * 20 * c[5])))

    peak = np.maximum(acc(np.zeros_like(span)), acc(span))
    a, b, k = 60.0 * c[5], 24.0 * c[4], 6.0 * c[3]
    with np.errstate(divide='ignore', invalid='ignore'):
        root = np.sqrt(np.maximum(b * b - 4 * a * k, 0.0))
        quadratic = np.abs(a) > 1e-12
        candidates = [np.where(quadratic, (-b + root) / (2 * a), -k / b),
                      np.where(quadratic, (-b - root) / (2 * a), np.nan)]
    real = (b * b - 4 * a * k >= 0.0) | ~quadratic
    for s in candidates:
        inside = real & np.isfinite(s) & (s >= 0.0) & (s <= span)
        peak = np.where(inside, np.maximum(peak, acc(np.where(inside, s, 0.0))), peak)
    return peak


@dataclass(frozen=True)
class ControllerCurve:
    """
    Dense samples of a trajectory as the controller plays it (see the module docstring).

    :ivar trajectory: the trajectory (planner convention: rad, s).
    :ivar t: time from start of every sample (s), shape ``(n,)``.
    :ivar q: positions (rad), shape ``(n, dof)``; likewise ``qd`` (rad/s), ``qdd`` (rad/s^2).
    :ivar margin: m the polyline through the samples may be from the curve.
    :ivar link_lengths: the arm's link lengths (m).
    """

    trajectory: Trajectory
    t: FloatArray
    q: FloatArray
    qd: FloatArray
    qdd: FloatArray
    margin: float
    link_lengths: FloatArray
    coefficients: FloatArray

    @classmethod
    def build(cls, trajectory: Trajectory, link_lengths: ArrayLike,
              margin: float = CHORD_MARGIN, max_step: float = MAX_STEP) -> 'ControllerCurve':
        """Sample ``trajectory`` (see the module docstring)."""
        lengths = np.asarray(link_lengths, float)
        t = np.asarray(trajectory.t, float)
        q = np.asarray(trajectory.q, float)
        if len(t) < 2:
            zero = np.zeros_like(q)
            return cls(trajectory, t.copy(), q.copy(), zero, zero.copy(), margin, lengths,
                       np.zeros((6, 0, q.shape[1])))
        c = quintic_coefficients(trajectory)
        span = np.diff(t)
        # Weight of each joint's deviation in metres: (L1 + L2, L2) for the two-link arm.
        weights = np.cumsum(lengths[::-1])[::-1]
        peak = peak_acceleration(c, span)
        by_margin = np.ceil(span * np.sqrt((peak @ weights) / (8.0 * margin)))
        # |q'| <= the larger end speed + A T / 2 over a segment whose |q''| <= A.
        qd = np.abs(np.asarray(trajectory.qd, float))
        speed = np.maximum(qd[:-1], qd[1:]) + 0.5 * peak * span[:, None]
        by_step = np.ceil(span * np.max(speed, axis=1) / max_step)
        count = np.maximum(1, np.maximum(by_margin, by_step)).astype(int)
        segment = np.repeat(np.arange(len(span)), count)
        first = np.cumsum(count) - count
        local = (np.arange(len(segment)) - np.repeat(first, count)) / np.repeat(count, count) \
            * span[segment]
        dq, dqd, dqdd = evaluate(c[:, segment], local)
        tail = (np.asarray(trajectory.qd, float)[-1:], np.asarray(trajectory.qdd, float)[-1:])
        return cls(trajectory, np.concatenate([t[segment] + local, t[-1:]]),
                   np.concatenate([dq, q[-1:]]), np.concatenate([dqd, tail[0]]),
                   np.concatenate([dqdd, tail[1]]), margin, lengths, c)

    def __len__(self) -> int:
        return len(self.t)

    def sample(self, time: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Position, velocity, acceleration at ``time`` (s), clamped to the trajectory."""
        t = np.asarray(self.trajectory.t, float)
        if len(t) < 2 or time >= t[-1]:
            return self.q[-1].copy(), np.zeros_like(self.q[-1]), np.zeros_like(self.q[-1])
        time = max(float(time), float(t[0]))
        i = min(int(np.searchsorted(t, time, side='right')) - 1, len(t) - 2)
        q, qd, qdd = evaluate(self.coefficients[:, [i]], np.array([time - t[i]]))
        return q[0], qd[0], qdd[0]


def locate(curve: ControllerCurve, q: ArrayLike, since: int = 0) -> tuple[int, float]:
    """
    Find the sample where the arm is: the earliest of the nearest, from ``since`` on.

    :param q: the arm's joint state (rad).
    :param since: where the arm was last found (progress never goes back).
    :return: ``(index, tracking error)``: the error is the arm's distance (rad, Euclidean in
        joint space) from the polyline within :data:`LOCATE_WINDOW` samples of that one (the
        nearest sample by the largest joint offset need not border the nearest segment).
    """
    q = np.asarray(q, float)
    since = min(max(int(since), 0), len(curve) - 1)
    distance = np.max(np.abs(curve.q[since:] - q), axis=1)
    index = since + int(np.flatnonzero(distance <= distance.min() + LOCATE_SLACK)[0])
    around = curve.q[max(index - LOCATE_WINDOW, 0):index + LOCATE_WINDOW + 1]
    if len(around) == 1:
        return index, float(np.linalg.norm(q - around[0]))
    a, ab = around[:-1], np.diff(around, axis=0)
    u = np.clip(np.einsum('ij,ij->i', q - a, ab)
                / np.maximum(np.einsum('ij,ij->i', ab, ab), 1e-300), 0.0, 1.0)
    return index, float(np.min(np.linalg.norm(a + u[:, None] * ab - q, axis=1)))


@dataclass(frozen=True)
class RemainderCheck:
    """
    The verdict on what remains of a trajectory.

    :ivar safe: every interval is certified and the arm is clear now.
    :ivar touching: the arm's current configuration is within the clearance of an obstacle.
    :ivar blocked_at: time from the trajectory's start (s) of the first interval not
        certified; None when safe (or only touching).
    """

    safe: bool
    touching: bool = False
    blocked_at: float | None = None


def check_polyline(q_path: ArrayLike, link_lengths: ArrayLike, scene: Scene,
                   margin: float) -> FloatArray:
    """Certify every interval of a joint polyline ``(n, dof)``: bools ``(n - 1,)``."""
    q_path = np.atleast_2d(np.asarray(q_path, float))
    if len(q_path) < 2 or len(scene.obstacles) == 0:
        return np.ones(max(len(q_path) - 1, 0), dtype=bool)
    return interval_safety_axis_first(q_path.T, link_lengths, scene, margin=margin,
                                      subdivisions=SUBDIVISIONS)


def check_remainder(curve: ControllerCurve, index: int, q_now: ArrayLike,
                    scene: Scene) -> RemainderCheck:
    """
    Check the rest of the curve, from the arm's state ``q_now`` (at sample ``index``) on.

    The polyline is ``q_now``, then the samples from ``index`` to the end.
    """
    q_now = np.asarray(q_now, float)
    if len(scene.obstacles) == 0:
        return RemainderCheck(True)
    touching = bool(in_collision(q_now, curve.link_lengths, scene))
    path = np.vstack([q_now, curve.q[index:]])
    certified = check_polyline(path, curve.link_lengths, scene, curve.margin)
    if certified.all() and not touching:
        return RemainderCheck(True)
    blocked = None
    if not certified.all():
        first = int(np.argmin(certified))
        blocked = float(curve.t[max(index + first - 1, index)])
    return RemainderCheck(False, touching, blocked)
