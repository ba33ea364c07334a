"""
Stop trajectories: from the arm's moving state to rest within the acceleration limits.

:func:`braking_along` stops the arm *along the path it is executing*, so it stays on the part
of the path that was certified. The path is the controller's curve ``q(tau)`` of the executing
trajectory (:class:`~trajga_ros.control.replan_curve.ControllerCurve`), re-timed: ``tau`` runs at
the rate ``sigma = d tau / dt``, from the arm's rate now (1 when it follows the trajectory) down
to 0. The joint acceleration is then

    q_dd = q''(tau) sigma^2 + q'(tau) sigma_dot,

and every joint must keep ``|q_dd_j| <= a_j``: for each joint that moves along the path
(``q'_j != 0``) this bounds ``sigma_dot`` from below and above; the stop takes the most negative
``sigma_dot`` they allow (never a positive one; a joint whose ``|q''_j| sigma^2`` alone is
beyond its limit may keep that much) on each interval between two samples of the
curve, with ``sigma^2`` linear in ``tau`` over it (constant ``sigma_dot``, as toppra's
``ParametrizeConstAccel``): ``sigma_{k+1}^2 = sigma_k^2 + 2 sigma_dot_k dtau_k`` and
``dt_k = 2 dtau_k / (sigma_k + sigma_{k+1})``. Where ``sigma^2`` would fall below 0 the arm is
at rest. The velocities only shrink, so the velocity limits hold too. A stop may first go on
along the path at its rate (``cruise``: a stop from a state heard some time ago); its
deceleration then ramps up over :data:`RAMP` s (any fraction of a feasible ``sigma_dot`` is
feasible: the bounds are linear in it).

:func:`braking_straight` stops an arm that is off its path (pushed): every joint decelerates
at a constant rate so that all stop together, along the straight joint-space line of the
current velocity, at most ``a_j`` each.

Both return a :class:`~trajga_ros.core.timing.Trajectory` from the arm's state (``t = 0``) to
rest (last velocity 0). Pure numpy and floats: unit-tested without a graph.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike
from trajga_ros.control.replan_curve import ControllerCurve, FloatArray
from trajga_ros.core.timing import Trajectory

#: Braking uses this fraction of ``max_acceleration`` at the points, so that the controller's
#: quintic between them stays within the limits.
BRAKING_FRACTION = 0.9
#: Path rates (1 = the trajectory's own speed) the arm's measured one is clamped to.
RATE_RANGE = (0.0, 2.0)
#: A joint moving slower than this along the path (rad per trajectory-second) bounds nothing.
STILL = 1e-9
#: After a cruise, the deceleration grows over this many seconds (from a fifth of the bound):
#: a jump from cruising to full braking within one interval makes the controller's quintic
#: overshoot the limits between the two points.
RAMP = 0.05


def path_rate(qd_path: ArrayLike, qd_arm: ArrayLike | None) -> float:
    """
    Return the arm's rate along the path: its velocity projected on the path's (1: unknown).

    :param qd_path: ``q'(tau)`` (rad per trajectory-second).
    :param qd_arm: the arm's joint velocities (rad/s), or None / empty when not reported.
    """
    qd_path = np.asarray(qd_path, float)
    arm = np.asarray(qd_arm if qd_arm is not None else [], float)
    norm = float(qd_path @ qd_path)
    if arm.shape != qd_path.shape or not np.all(np.isfinite(arm)):
        return 1.0
    if norm <= STILL:
        return 0.0
    return min(max(float(arm @ qd_path) / norm, RATE_RANGE[0]), RATE_RANGE[1])


def _deceleration(qp: FloatArray, qpp: FloatArray, sigma: float, amax: FloatArray) -> float:
    """Return the most negative ``sigma_dot`` (never positive) the joint limits allow."""
    lowest, highest = -math.inf, math.inf
    for j in range(len(qp)):
        v, curve = float(qp[j]), float(qpp[j]) * sigma * sigma
        if abs(v) <= STILL:
            continue
        # Each joint may keep the acceleration the path's curvature alone gives it now (it
        # cannot be lowered by the path rate's change): stopping never makes it worse.
        limit = max(float(amax[j]), abs(curve))
        a, b = (-limit - curve) / v, (limit - curve) / v
        lowest, highest = max(lowest, min(a, b)), min(highest, max(a, b))
    if lowest == -math.inf:
        return -math.inf
    return min(lowest if lowest <= highest else highest, 0.0)


def braking_along(curve: ControllerCurve, tau0: float, max_acceleration: ArrayLike,
                  rate: float = 1.0, fraction: float = BRAKING_FRACTION,
                  cruise: float = 0.0) -> Trajectory:
    """
    Stop along the curve from its time ``tau0`` (s), moving at ``rate`` (see the docstring).

    :param curve: the executing trajectory's curve.
    :param tau0: where the arm is, in the trajectory's time (s).
    :param max_acceleration: rad/s^2 per joint.
    :param rate: the arm's rate along the path now (:func:`path_rate`).
    :param fraction: of ``max_acceleration`` used.
    :param cruise: s (from ``t = 0``) the arm goes on at ``rate`` before it brakes, to the
        first sample of the curve after them: a stop starting from a state heard some time
        ago (stamped with that state's time) cannot brake in the past.
    :return: the stop, from ``curve.sample(tau0)`` at ``t = 0`` to rest.
    """
    amax = np.broadcast_to(np.asarray(max_acceleration, float), curve.q[0].shape) * fraction
    q, qp, qpp = curve.sample(tau0)
    later = np.flatnonzero(curve.t > tau0 + 1e-12)
    taus = [float(tau0)] + curve.t[later].tolist()
    points_q, points_p, points_pp = [q], [qp], [qpp]
    points_q += list(curve.q[later])
    points_p += list(curve.qd[later])
    points_pp += list(curve.qdd[later])
    sigma2, time = max(rate, 0.0) ** 2, 0.0
    t_out, q_out, qd_out, qdd_out = [], [], [], []
    for k in range(len(taus) - 1):
        sigma = math.sqrt(sigma2)
        if sigma <= 1e-9:
            break
        sd = 0.0 if time < cruise else _deceleration(points_p[k], points_pp[k], sigma, amax)
        if cruise > 0.0 and not math.isinf(sd):
            sd *= min(1.0, max(time - cruise, 0.0) / RAMP + 0.2)
        t_out.append(time)
        q_out.append(points_q[k])
        qd_out.append(points_p[k] * sigma)
        qdd_out.append(points_pp[k] * sigma2 + points_p[k] * (0.0 if math.isinf(sd) else sd))
        dtau = taus[k + 1] - taus[k]
        following = sigma2 + 2.0 * sd * dtau
        if following <= 0.0:
            stop = 0.0 if math.isinf(sd) else sigma2 / (-2.0 * sd)
            time += 2.0 * stop / sigma
            q_end, _, _ = curve.sample(taus[k] + stop)
            return _finish(t_out, q_out, qd_out, qdd_out, time, q_end,
                           points_p[k] * (0.0 if math.isinf(sd) else sd))
        time += 2.0 * dtau / (sigma + math.sqrt(following))
        sigma2 = following
    # At rest already, or the trajectory's end (at rest) came first.
    last = points_q[len(t_out)] if len(t_out) < len(points_q) else points_q[-1]
    if t_out:
        return _finish(t_out, q_out, qd_out, qdd_out, time, last, np.zeros_like(last))
    zero = np.zeros((1, len(q)))
    return Trajectory(np.zeros(1), np.asarray(last, float)[None].copy(), zero, zero.copy())


def _finish(t: list, q: list, qd: list, qdd: list, time: float, q_end: FloatArray,
            qdd_end: FloatArray) -> Trajectory:
    """Close a stop with its point at rest at ``time`` (s)."""
    times = np.array(t + [max(time, t[-1] + 1e-6)])
    return Trajectory(times, np.array(q + [q_end], float),
                      np.array(qd + [np.zeros_like(q_end)], float),
                      np.array(qdd + [np.asarray(qdd_end, float)], float))


def braking_straight(q: ArrayLike, qd: ArrayLike, max_acceleration: ArrayLike,
                     samples: int = 8, cruise: float = 0.0) -> Trajectory:
    """
    Stop along the line of the current joint velocity, all joints together.

    With ``T = max_j |qd_j| / a_j``, ``q(t) = q + qd t - qd t^2 / (2 T)``: each joint
    decelerates at ``|qd_j| / T <= a_j``.

    :param q: positions now (rad); ``qd``: velocities now (rad/s).
    :param samples: points of the trajectory (the motion is exact at each).
    :param cruise: s the arm goes on at ``qd`` first (a stop from a state heard that long ago).
    """
    q, qd = np.asarray(q, float), np.asarray(qd, float)
    amax = np.broadcast_to(np.asarray(max_acceleration, float), q.shape)
    duration = float(np.max(np.abs(qd) / amax))
    if duration <= 1e-9:
        zero = np.zeros((1, len(q)))
        return Trajectory(np.zeros(1), q[None].copy(), zero, zero.copy())
    t = np.linspace(0.0, duration, samples)[:, None]
    deceleration = -qd / duration
    stop = Trajectory(t[:, 0], q + qd * t + 0.5 * deceleration * t ** 2,
                      qd + deceleration * t, np.broadcast_to(deceleration, (samples, len(q)))
                      .copy())
    if cruise <= 0.0:
        return stop
    return Trajectory(np.concatenate([[0.0], stop.t + cruise]),
                      np.vstack([q, stop.q + qd * cruise]), np.vstack([qd, stop.qd]),
                      np.vstack([np.zeros_like(q), stop.qdd]))
