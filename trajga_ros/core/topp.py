"""
Time-optimal progress along a joint path: the spline's derivatives and the two passes.

The path is the natural C2 cubic spline through the joint waypoints, parameterised by the
cumulative joint-space distance ``s`` (rad). Along it the state is ``x = sd^2`` and the control
``u = sdd``, constant on each interval between waypoints, so ``x[i+1] = x[i] + 2 ds[i] u[i]``;
the joint velocity and acceleration are ``qd = q'(s) sd`` and ``qdd = q''(s) x + q'(s) u``. The
limits ``|qd| <= max_velocity`` and ``|qdd| <= max_acceleration`` are linear in ``(x, u)`` and
imposed at both ends of every interval (TOPP-RA's "interpolation" discretisation, Pham & Pham
2018, "A new approach to time-optimal path parameterization based on reachability analysis",
IEEE T-RO 34(3), eq. 14). The fastest rest-to-rest progress is their two-pass solution: a
backward pass computes the largest ``x`` from which the end can still be reached at rest (the
controllable sets, their eq. 20), a forward pass takes the largest ``u`` that keeps ``x`` inside
them (their Theorem 1: this greedy choice is time-optimal; but see below). With two constraint
rows per joint and interval end the sets are intervals ``[0, K]`` whose upper end is the minimum
of a few affine functions of the next one (:class:`LimitRows`), so both passes are a scalar loop
over the waypoints instead of a linear program per step; ``toppra``, which solves the same
problem with linear programs, is the tests' oracle.

The greedy choice is optimal only where the largest state reachable in one step grows with the
state it starts from. At a sharp corner of a coarse path (``|2 ds q''| > |q'|`` at an end of
an interval) a row's gain ``1 + 2 ds g`` can be negative: the faster the arm
enters the interval, the slower it must leave it, and entering at the largest ``x`` can force
``x = 0`` at the next waypoint. Inside the path that is a stop at the corner; at the last-but-one
waypoint it is a dead end, since the last interval, at rest at both of its ends with a constant
``u``, never ends (``dt = 2 ds / (sd[i] + sd[i+1])`` with both zero; toppra's solution has the
same flaw). :func:`rest_to_rest` therefore puts a floor under ``x`` there when that interval has
a negative gain, the floor that gives the shortest duration (a one-dimensional search).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from trajga_ros.fast.interface import FLOOR_GRID, FLOOR_STEPS, TOPP_TINY

FloatArray = NDArray[np.float64]


def spline_derivatives(q: FloatArray, ds: FloatArray) -> tuple[FloatArray, FloatArray]:
    """
    First and second derivatives in ``s`` at the knots of the natural cubic spline through ``q``.

    The second derivatives ``M`` solve the tridiagonal system ``h[i-1] M[i-1] + 2 (h[i-1] +
    h[i]) M[i] + h[i] M[i+1] = 6 (d[i] - d[i-1])`` with ``M[0] = M[n-1] = 0`` and ``d`` the chord
    slopes (de Boor, *A Practical Guide to Splines*, ch. IV); then ``q'[i] = d[i] - h[i] (2 M[i] +
    M[i+1]) / 6`` and, at the last knot, ``d[-1] + h[-1] (M[-2] + 2 M[-1]) / 6``.

    :param q: knots (rad), shape ``(n, dof)``, ``n >= 2``.
    :param ds: knot spacing ``h`` (rad), shape ``(n - 1,)``, all > 0.
    :return: ``q'`` (dimensionless) and ``q''`` (1/rad), each ``(n, dof)``.
    """
    slope = np.diff(q, axis=0) / ds[:, None]
    m = np.zeros_like(q)
    if len(q) > 2:
        m[1:-1] = _solve_tridiagonal(ds[:-1], 2.0 * (ds[:-1] + ds[1:]), ds[1:],
                                     6.0 * np.diff(slope, axis=0))
    dq = np.empty_like(q)
    dq[:-1] = slope - ds[:, None] * (2.0 * m[:-1] + m[1:]) / 6.0
    dq[-1] = slope[-1] + ds[-1] * (m[-2] + 2.0 * m[-1]) / 6.0
    return dq, m


def _solve_tridiagonal(lower: FloatArray, diagonal: FloatArray, upper: FloatArray,
                       rhs: FloatArray) -> FloatArray:
    """
    Solve a diagonally dominant tridiagonal system (the Thomas algorithm) for each column.

    :param lower: sub-diagonal, ``lower[i]`` multiplies unknown ``i - 1`` in row ``i``
        (``lower[0]`` unused); ``diagonal`` and ``upper`` likewise (``upper[-1]`` unused).
    :param rhs: right-hand sides, shape ``(n, columns)``.
    :return: the solution, shape of ``rhs``.
    """
    a, b, c = lower.tolist(), diagonal.tolist(), upper.tolist()
    n = len(b)
    pivot = [0.0] * n  # 1 / (b[i] - a[i] c'[i-1]), the same for every column
    ratio = [0.0] * n  # c'[i] = c[i] pivot[i]
    previous = 0.0
    for i in range(n):
        pivot[i] = 1.0 / (b[i] - a[i] * previous)
        previous = ratio[i] = c[i] * pivot[i]
    columns = []
    for d in rhs.T.tolist():
        value = 0.0
        for i in range(n):
            value = d[i] = (d[i] - a[i] * value) * pivot[i]
        for i in range(n - 2, -1, -1):
            value = d[i] = d[i] - ratio[i] * value
        columns.append(d)
    return np.array(columns).T


class LimitRows:
    """
    The limits along the path as bounds on the squared path speed ``x = sd^2``, rest to rest.

    On interval ``i`` each joint's acceleration at either end, ``a u + b x`` with ``(a, b) =
    (q'[i], q''[i])`` at the start and ``(q'[i+1] + 2 ds q''[i+1], q''[i+1])`` at the end (where
    the state is ``x + 2 ds u``), must lie in ``[-amax, amax]``: ``g x - w <= u <= g x + w`` with
    ``g = -b / a`` and ``w = amax / |a|``. Every pair of such rows and ``x + 2 ds u >= 0`` bound
    ``x`` alone (``accel_bound``), as does the velocity limit ``x <= (vmax / |q'|)^2``; the row
    that depends on the next set, ``x + 2 ds u <= K[i+1]``, gives ``x <= (K[i+1] + 2 ds w) / e``
    with ``e = 1 + 2 ds g`` for each row with ``e > 0``. The forward pass moves to ``x[i+1] =
    min(K[i+1], min(e x[i] + 2 ds w))``, the largest reachable state. Scaling an interval's
    acceleration limits scales its ``w`` and so its acceleration bounds and offsets alone.

    :param dq: ``q'`` at the knots, shape ``(n, dof)``; ``ddq``: ``q''``, same shape.
    :param ds: knot spacing (rad), shape ``(n - 1,)``.
    :param vmax: velocity limits (rad/s), ``amax``: acceleration limits (rad/s^2), ``(dof,)``.
    """

    def __init__(self, dq: FloatArray, ddq: FloatArray, ds: FloatArray, vmax: FloatArray,
                 amax: FloatArray) -> None:
        h = ds[:, None]
        a = np.concatenate([dq[:-1], dq[1:] + 2.0 * h * ddq[1:]], axis=1)  # (n - 1, 2 dof)
        b = np.concatenate([ddq[:-1], ddq[1:]], axis=1)
        limit = np.concatenate([amax, amax])
        moving = np.abs(a) > TOPP_TINY
        safe_a = np.where(moving, a, 1.0)
        w = np.where(moving, limit / np.abs(safe_a), np.inf)
        g = np.where(moving, -b / safe_a, 0.0)
        with np.errstate(divide='ignore', invalid='ignore'):
            speed = np.abs(dq[:-1])
            self.velocity_bound = np.min(np.where(speed > TOPP_TINY, vmax / speed, np.inf) ** 2,
                                         axis=1)
            bound = np.min(np.where(moving, np.inf, limit / np.abs(b)), axis=1)
            spread = np.abs(g[:, :, None] - g[:, None, :])
            pair = np.where(spread > TOPP_TINY, (w[:, :, None] + w[:, None, :]) / spread, np.inf)
            bound = np.minimum(bound, pair.min(axis=(1, 2)))
            slow = -g - 1.0 / (2.0 * h)  # x + 2 ds u >= 0 against each upper row
            self.accel_bound = np.minimum(bound, np.where(slow > TOPP_TINY, w / slow,
                                                          np.inf).min(axis=1))
        self.ds = ds
        self.gain = 1.0 + 2.0 * h * g
        self.offset = 2.0 * h * w
        ahead = self.gain > TOPP_TINY
        safe_gain = np.where(ahead, self.gain, 1.0)
        self.slope = np.where(ahead, 1.0 / safe_gain, 0.0)
        self.intercept = np.where(ahead, self.offset / safe_gain, np.inf)

    def fastest_progress(self, scale: FloatArray) -> FloatArray:
        """
        Compute the time-optimal ``x`` at the knots with the acceleration limits times ``scale``.

        :param scale: per interval, in ``(0, 1]``, shape ``(n - 1,)``.
        :return: ``x`` ((rad/s)^2 of path length), shape ``(n,)``, zero at both ends.
        """
        bound = np.minimum(self.velocity_bound, scale * self.accel_bound)
        intercept, offset = scale[:, None] * self.intercept, scale[:, None] * self.offset
        return rest_to_rest(bound.tolist(), self.slope.tolist(), intercept.tolist(),
                            self.gain.tolist(), offset.tolist(), self.ds.tolist())


def rest_to_rest(bound: list, slope: list, intercept: list, gain: list, offset: list,
                 ds: list) -> FloatArray:
    """
    Run :func:`two_passes`; with a negative gain before the last interval, also with floors.

    The floor ``L`` on ``x[-2]`` ranges over ``[0, min(K[-2], offset[-2])]`` (every state
    reachable at the last-but-one waypoint then reaches ``L``), searched for the shortest
    :func:`duration` on a grid (:data:`~trajga_ros.fast.interface.FLOOR_GRID` points), then by
    golden sections (:data:`~trajga_ros.fast.interface.FLOOR_STEPS`) around its best point; the
    best profile evaluated, ``L = 0`` (the plain passes) included, is returned.

    :param ds: knot spacing (rad), one per interval; the other lists as :func:`two_passes`'.
    :return: ``x`` ((rad/s)^2) at the knots.
    """
    m = len(bound)
    x = two_passes(bound, slope, intercept, gain, offset, 0.0)
    if m < 3 or min(gain[m - 2]) >= 0.0:
        return x
    top = min(bound[m - 1], min(intercept[m - 1]), min(offset[m - 2]))
    best = [duration(x, ds), x]

    def time_with(floor: float) -> float:
        profile = two_passes(bound, slope, intercept, gain, offset, floor)
        time = duration(profile, ds)
        if time < best[0]:
            best[:] = [time, profile]
        return time

    # The duration need not be unimodal in the floor: first a grid, then golden sections in
    # the two cells around the grid's best point.
    step = top / FLOOR_GRID
    times = [time_with(step * k) for k in range(1, FLOOR_GRID + 1)]
    centre = 1 + times.index(min(times))
    low, high = step * (centre - 1), step * min(centre + 1, FLOOR_GRID)
    ratio = 0.5 * (math.sqrt(5.0) - 1.0)
    a, b = high - ratio * (high - low), low + ratio * (high - low)
    time_a, time_b = time_with(a), time_with(b)
    for _ in range(FLOOR_STEPS):
        if time_a <= time_b:  # a minimum lies in [low, b]
            high, b, time_b = b, a, time_a
            a = high - ratio * (high - low)
            time_a = time_with(a)
        else:
            low, a, time_a = a, b, time_b
            b = low + ratio * (high - low)
            time_b = time_with(b)
    return best[1]


def duration(x: FloatArray, ds: list) -> float:
    """
    Time (s) along the knots at squared path speeds ``x``: ``sum 2 ds / (sd[i] + sd[i+1])``.

    ``u`` is constant on each interval; an interval at rest at both ends counts ``2 ds / 1e-12``.
    """
    sd = np.sqrt(x).tolist()
    total = 0.0
    for i, step in enumerate(ds):  # in order, as the compiled twin sums
        total += 2.0 * step / max(sd[i] + sd[i + 1], 1e-12)
    return total


def two_passes(bound: list, slope: list, intercept: list, gain: list,
               offset: list, floor: float = 0.0) -> FloatArray:
    """
    Run the backward pass (controllable sets ``[0, K]``), then the greedy forward pass.

    ``K[i] = min(bound[i], min_j(slope[i][j] K[i+1] + intercept[i][j]))`` from ``K[-1] = 0``;
    ``x[i+1] = min(K[i+1], min_j(gain[i][j] x[i] + offset[i][j]))`` from ``x[0] = 0``. A
    ``floor`` > 0 (at most ``K[-2]`` and every ``offset[-2][j]``) keeps ``x[-2] >= floor``:
    ``K[-3]`` is also at most ``(offset[-2][j] - floor) / -gain[-2][j]`` for each negative gain.
    """
    n = len(bound) + 1
    reach = [0.0] * n
    for i in range(n - 2, -1, -1):
        best = bound[i]
        after = reach[i + 1]
        for s, c in zip(slope[i], intercept[i]):
            candidate = s * after + c
            if candidate < best:
                best = candidate
        if floor > 0.0 and i == n - 3:
            for k, c in zip(gain[i], offset[i]):
                if k < 0.0 and (c - floor) / -k < best:
                    best = (c - floor) / -k
        reach[i] = best
    x = [0.0] * n
    for i in range(n - 1):
        best = reach[i + 1]
        now = x[i]
        for k, c in zip(gain[i], offset[i]):
            candidate = k * now + c
            if candidate < best:
                best = candidate
        x[i + 1] = best if best > 0.0 else 0.0
    return np.array(x)
