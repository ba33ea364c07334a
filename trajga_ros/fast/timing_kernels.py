"""
The time parameterisation, compiled: spline, limit rows, two passes, quintic check, rounds.

:func:`parameterise` computes what :func:`trajga_ros.core.timing.time_parameterise` does after
the waypoints are checked and de-duplicated, with the same equations in the same order
(:func:`trajga_ros.core.topp.spline_derivatives`, :class:`~trajga_ros.core.topp.LimitRows`,
:func:`~trajga_ros.core.topp.rest_to_rest`,
:func:`~trajga_ros.core.timing.quintic_peak_acceleration` and the rounds that slow down where
the controller's quintic overshoots); that numpy code stays the reference and the tests compare
both. Used when the kernels are :func:`trajga_ros.fast.available`. Units: rad, s.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from trajga_ros.fast.interface import FLOOR_GRID, FLOOR_STEPS, TOPP_TINY
from trajga_ros.fast.quintic import quintic_terms


@numba.njit(cache=True)
def two_passes(bound: np.ndarray, slope: np.ndarray, intercept: np.ndarray,
               gain: np.ndarray, offset: np.ndarray, floor: float) -> np.ndarray:
    """
    Run the backward pass (controllable sets ``[0, K]``), then the greedy forward pass.

    :param bound: per interval, the bound on ``x`` alone, shape ``(m,)``; ``slope``,
        ``intercept``: the rows ``x <= slope K[i+1] + intercept``, ``gain``, ``offset``: the
        rows ``x[i+1] <= gain x[i] + offset``, each ``(m, rows)``.
    :param floor: the least ``x[-2]`` ((rad/s)^2), 0 for none (as
        :func:`trajga_ros.core.topp.two_passes`).
    :return: ``x`` at the ``m + 1`` knots.
    """
    m = bound.shape[0]
    reach = np.zeros(m + 1)
    for i in range(m - 1, -1, -1):
        best = bound[i]
        after = reach[i + 1]
        for j in range(slope.shape[1]):
            candidate = slope[i, j] * after + intercept[i, j]
            if candidate < best:
                best = candidate
        if floor > 0.0 and i == m - 2:
            for j in range(gain.shape[1]):
                k = gain[i, j]
                if k < 0.0 and (offset[i, j] - floor) / -k < best:
                    best = (offset[i, j] - floor) / -k
        reach[i] = best
    x = np.zeros(m + 1)
    for i in range(m):
        best = reach[i + 1]
        now = x[i]
        for j in range(gain.shape[1]):
            candidate = gain[i, j] * now + offset[i, j]
            if candidate < best:
                best = candidate
        x[i + 1] = best if best > 0.0 else 0.0
    return x


#: The controller's quintic (:func:`trajga_ros.fast.quintic.quintic_terms`), compiled as it is.
_quintic_terms = numba.njit(cache=True)(quintic_terms)


@numba.njit(cache=True)
def duration(x: np.ndarray, ds: np.ndarray) -> float:
    """Return ``sum 2 ds / (sd[i] + sd[i+1])`` (s), as :func:`trajga_ros.core.topp.duration`."""
    total = 0.0
    for i in range(ds.shape[0]):
        total += 2.0 * ds[i] / max(np.sqrt(x[i]) + np.sqrt(x[i + 1]), 1e-12)
    return total


@numba.njit(cache=True)
def rest_to_rest(bound: np.ndarray, slope: np.ndarray, intercept: np.ndarray,
                 gain: np.ndarray, offset: np.ndarray, ds: np.ndarray) -> np.ndarray:
    """
    Return the fastest ``x`` of :func:`two_passes` over floors on ``x[-2]``, as the reference.

    The same grid and golden sections as :func:`trajga_ros.core.topp.rest_to_rest`.
    """
    m = bound.shape[0]
    x = two_passes(bound, slope, intercept, gain, offset, 0.0)
    if m < 3 or gain[m - 2].min() >= 0.0:
        return x
    top = min(bound[m - 1], intercept[m - 1].min(), offset[m - 2].min())
    best, best_time = x, duration(x, ds)
    step = top / FLOOR_GRID
    centre, centre_time = 1, np.inf
    for k in range(1, FLOOR_GRID + 1):
        x = two_passes(bound, slope, intercept, gain, offset, step * k)
        time = duration(x, ds)
        if time < best_time:
            best, best_time = x, time
        if time < centre_time:
            centre, centre_time = k, time
    low, high = step * (centre - 1), step * min(centre + 1, FLOOR_GRID)
    ratio = 0.5 * (math.sqrt(5.0) - 1.0)
    a, b = high - ratio * (high - low), low + ratio * (high - low)
    x = two_passes(bound, slope, intercept, gain, offset, a)
    time_a = duration(x, ds)
    if time_a < best_time:
        best, best_time = x, time_a
    x = two_passes(bound, slope, intercept, gain, offset, b)
    time_b = duration(x, ds)
    if time_b < best_time:
        best, best_time = x, time_b
    for _ in range(FLOOR_STEPS):
        if time_a <= time_b:
            high, b, time_b = b, a, time_a
            a = high - ratio * (high - low)
            x = two_passes(bound, slope, intercept, gain, offset, a)
            time_a = duration(x, ds)
            time = time_a
        else:
            low, a, time_a = a, b, time_b
            b = low + ratio * (high - low)
            x = two_passes(bound, slope, intercept, gain, offset, b)
            time_b = duration(x, ds)
            time = time_b
        if time < best_time:
            best, best_time = x, time
    return best


@numba.njit(cache=True)
def quintic_peaks(t: np.ndarray, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                  max_acceleration: np.ndarray, samples: int) -> np.ndarray:
    """
    Largest ``|qdd| / max_acceleration`` of each interval under the quintic through its ends.

    :return: shape ``(n - 1,)``.
    """
    n, dof = q.shape
    peaks = np.zeros(n - 1)
    for i in range(n - 1):
        h = t[i + 1] - t[i]
        worst = 0.0
        for j in range(dof):
            dq = q[i + 1, j] - q[i, j]
            v0, v1, a0, a1 = qd[i, j], qd[i + 1, j], qdd[i, j], qdd[i + 1, j]
            c3, c4, c5 = _quintic_terms(0.0, dq, v0, v1, a0, a1, h)
            for k in range(samples):
                s = h * k / (samples - 1)
                value = abs(a0 + s * (6.0 * c3 + s * (12.0 * c4 + s * 20.0 * c5))) \
                    / max_acceleration[j]
                if value > worst:
                    worst = value
        peaks[i] = worst
    return peaks


@numba.njit(cache=True)
def spline_derivatives(q: np.ndarray, ds: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return ``q'`` and ``q''`` at the knots of the natural cubic spline (Thomas algorithm)."""
    n, dof = q.shape
    slope = np.empty((n - 1, dof))
    for i in range(n - 1):
        for j in range(dof):
            slope[i, j] = (q[i + 1, j] - q[i, j]) / ds[i]
    m = np.zeros((n, dof))
    inner = n - 2
    if inner > 0:
        pivot = np.empty(inner)
        ratio = np.empty(inner)
        previous = 0.0
        for r in range(inner):
            lower = ds[r] if r > 0 else 0.0
            pivot[r] = 1.0 / (2.0 * (ds[r] + ds[r + 1]) - lower * previous)
            previous = ratio[r] = ds[r + 1] * pivot[r]
        for j in range(dof):
            value = 0.0
            for r in range(inner):
                lower = ds[r] if r > 0 else 0.0
                value = (6.0 * (slope[r + 1, j] - slope[r, j]) - lower * value) * pivot[r]
                m[r + 1, j] = value
            for r in range(inner - 2, -1, -1):
                value = m[r + 1, j] - ratio[r] * value
                m[r + 1, j] = value
    dq = np.empty((n, dof))
    for i in range(n - 1):
        for j in range(dof):
            dq[i, j] = slope[i, j] - ds[i] * (2.0 * m[i, j] + m[i + 1, j]) / 6.0
    for j in range(dof):
        dq[n - 1, j] = slope[n - 2, j] + ds[n - 2] * (m[n - 2, j] + 2.0 * m[n - 1, j]) / 6.0
    return dq, m


@numba.njit(cache=True)
def limit_rows(dq: np.ndarray, ddq: np.ndarray, ds: np.ndarray, vmax: np.ndarray,
               amax: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          np.ndarray, np.ndarray]:
    """Return ``LimitRows``' velocity and acceleration bounds, gain, offset, slope, intercept."""
    n, dof = dq.shape
    rows = 2 * dof
    velocity = np.full(n - 1, np.inf)
    accel = np.full(n - 1, np.inf)
    gain = np.empty((n - 1, rows))
    offset = np.empty((n - 1, rows))
    slope = np.empty((n - 1, rows))
    intercept = np.empty((n - 1, rows))
    w = np.empty(rows)
    g = np.empty(rows)
    for i in range(n - 1):
        h = ds[i]
        for j in range(dof):
            speed = abs(dq[i, j])
            if speed > TOPP_TINY:
                velocity[i] = min(velocity[i], (vmax[j] / speed) ** 2)
        for r in range(rows):
            j = r % dof
            if r < dof:
                a, b = dq[i, j], ddq[i, j]
            else:
                a, b = dq[i + 1, j] + 2.0 * h * ddq[i + 1, j], ddq[i + 1, j]
            if abs(a) > TOPP_TINY:
                w[r] = amax[j] / abs(a)
                g[r] = -b / a
            else:
                w[r] = np.inf
                g[r] = 0.0
                if b != 0.0:
                    accel[i] = min(accel[i], amax[j] / abs(b))
        for r in range(rows):
            for k in range(rows):
                spread = abs(g[r] - g[k])
                if spread > TOPP_TINY:
                    accel[i] = min(accel[i], (w[r] + w[k]) / spread)
            slow = -g[r] - 1.0 / (2.0 * h)
            if slow > TOPP_TINY:
                accel[i] = min(accel[i], w[r] / slow)
            gain[i, r] = 1.0 + 2.0 * h * g[r]
            offset[i, r] = 2.0 * h * w[r]
            if gain[i, r] > TOPP_TINY:
                slope[i, r] = 1.0 / gain[i, r]
                intercept[i, r] = offset[i, r] / gain[i, r]
            else:
                slope[i, r] = 0.0
                intercept[i, r] = np.inf
    return velocity, accel, gain, offset, slope, intercept


@numba.njit(cache=True)
def parameterise(q: np.ndarray, vmax: np.ndarray, amax: np.ndarray, tolerance: float,
                 rounds: int, samples: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Time the de-duplicated waypoints ``q`` (``n >= 3``): ``t``, ``qd``, ``qdd`` at them.

    :param tolerance: ``PEAK_TOLERANCE``; ``rounds``: ``_ROUNDS``; ``samples``: ``_SAMPLES``.
    """
    n, dof = q.shape
    ds = np.empty(n - 1)
    for i in range(n - 1):
        total = 0.0
        for j in range(dof):
            total += (q[i + 1, j] - q[i, j]) ** 2
        ds[i] = np.sqrt(total)
    dq, ddq = spline_derivatives(q, ds)
    velocity, accel, gain, offset, slope, intercept = limit_rows(dq, ddq, ds, vmax, amax)
    scale = np.ones(n - 1)
    t = np.zeros(n)
    qd = np.zeros((n, dof))
    qdd = np.zeros((n, dof))
    u = np.empty(n - 1)
    for _ in range(rounds):
        bound = np.minimum(velocity, scale * accel)
        column = scale.reshape(-1, 1)
        x = rest_to_rest(bound, slope, column * intercept, gain, column * offset, ds)
        for i in range(n - 1):
            u[i] = (x[i + 1] - x[i]) / (2.0 * ds[i])
            t[i + 1] = t[i] + 2.0 * ds[i] / max(np.sqrt(x[i]) + np.sqrt(x[i + 1]), 1e-12)
        for i in range(n):
            if i == 0:
                u_at = u[0]
            elif i == n - 1:
                u_at = u[n - 2]
            else:
                u_at = 0.5 * (u[i - 1] + u[i])
            for j in range(dof):
                qd[i, j] = dq[i, j] * np.sqrt(x[i])
                qdd[i, j] = ddq[i, j] * x[i] + dq[i, j] * u_at
        for j in range(dof):
            qd[0, j] = 0.0
            qd[n - 1, j] = 0.0
        peak = quintic_peaks(t, q, qd, qdd, amax, samples)
        if peak.max() <= 1.0 + tolerance:
            break
        factor = np.ones(n - 1)
        for i in range(n - 1):
            if peak[i] > 1.0 + tolerance:
                factor[i] = 1.0 / max(peak[i], 1.0)
        spread = factor.copy()
        for i in range(1, n - 1):
            spread[i] = min(factor[i], factor[i - 1])
        for i in range(n - 2):
            factor[i] = min(spread[i], spread[i + 1])
        factor[n - 2] = spread[n - 2]
        scale *= factor
    return t, qd, qdd


def warm_up() -> None:
    """Compile, or load from numba's cache, the kernels (with the planner's argument types)."""
    q = np.stack([np.linspace(0.0, 1.0, 5), np.linspace(0.0, 0.5, 5) ** 2], axis=1)
    parameterise(q, np.ones(2), np.ones(2), 0.005, 2, 9)
