"""
Compiled path sampling and inverse kinematics for one candidate at a time.

The same arithmetic as the numpy reference, sample by sample: the ordered knots
(:meth:`trajga_ros.planning.model.PathModel.knots`), the Hermite cubic in Cartesian or polar
coordinates with its flat ends (:func:`trajga_ros.core.hermite.sample_path`, through the same
sampling matrix ``W`` and end-tangent weights), the closed-form inverse kinematics
(:meth:`~trajga_ros.robot.two_link.kinematics.TwoLinkArm.inverse_polar`, ``snap=False``), the
unwrap of a joint 1 over more than a turn (:func:`numpy.unwrap`) and the joint limits. Angles in
radians, lengths in metres.

The problem's constants travel in two arrays, indexed by the names below: ``fspec`` (float64)
and ``ispec`` (int64); :meth:`~trajga_ros.planning.model.PathModel.fast_spec` builds them.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from trajga_ros.fast.interface import LIMIT_TOLERANCE

# fspec: start, target, reference radius, link lengths, joint limits, q_start, q_target,
# clearance, margin, the objective's joint weights.
START_X, START_Y, TARGET_X, TARGET_Y, REFERENCE_RADIUS, L1, L2 = range(7)
LOWER1, UPPER1, LOWER2, UPPER2, Q_START1, Q_START2, Q_TARGET1, Q_TARGET2 = range(7, 15)
CLEARANCE, MARGIN, WEIGHT1, WEIGHT2 = 15, 16, 17, 18
FSPEC_SIZE = 19
# ispec: polar path, flat start, flat target, elbow up, unwrap, target turn checked,
# subdivisions, second look, joint-1 limits within [-pi, pi].
POLAR, FLAT_START, FLAT_TARGET, ELBOW_UP, UNWRAP, HAS_TARGET = range(6)
SUBDIVISIONS, SECOND_LOOK, NARROW = 6, 7, 8
ISPEC_SIZE = 9

TWO_PI = 2.0 * np.pi


@numba.njit(cache=True)
def np_mod(a: float, b: float) -> float:
    """``numpy.mod`` of floats for ``b > 0``: the remainder with the sign of ``b``."""
    mod = np.fmod(a, b)
    if mod != 0.0:
        if (b < 0.0) != (mod < 0.0):
            mod += b
    else:
        mod = 0.0
    return mod


@numba.njit(cache=True)
def ordered_knots(row: np.ndarray, fspec: np.ndarray, kx: np.ndarray, ky: np.ndarray) -> None:
    """
    Start, interior points in the order of their projection on start-target, target.

    A stable insertion sort, as the reference's ``argsort(kind='stable')``.

    :param row: interior points ``(x1, y1, x2, y2, ...)`` (m), shape ``(2k,)``.
    :param kx: out: knot x (m), shape ``(k + 2,)``; ``ky`` likewise.
    """
    k = row.shape[0] // 2
    dx = fspec[TARGET_X] - fspec[START_X]
    dy = fspec[TARGET_Y] - fspec[START_Y]
    key = np.empty(k)
    count = 0
    for i in range(k):
        x, y = row[2 * i], row[2 * i + 1]
        value = x * dx + y * dy
        j = count
        while j > 0 and key[j - 1] > value:
            key[j] = key[j - 1]
            kx[j] = kx[j - 1]
            ky[j] = ky[j - 1]
            j -= 1
        key[j] = value
        kx[j] = x
        ky[j] = y
        count += 1
    for j in range(k, 0, -1):
        kx[j] = kx[j - 1]
        ky[j] = ky[j - 1]
    kx[0], ky[0] = fspec[START_X], fspec[START_Y]
    kx[k + 1], ky[k + 1] = fspec[TARGET_X], fspec[TARGET_Y]


@numba.njit(cache=True)
def sample(kx: np.ndarray, ky: np.ndarray, weights: np.ndarray, end_weights: np.ndarray,
           fspec: np.ndarray, ispec: np.ndarray, first: np.ndarray, second: np.ndarray) -> None:
    """
    Sample the Hermite cubic through the knots (``sample_path`` of the reference).

    :param weights: the sampling matrix, shape ``(steps + 1, k + 2)``.
    :param end_weights: the end tangents' weights, shape ``(2, steps + 1)``.
    :param first: out: ``x`` (m) or ``psi`` (rad), shape ``(steps + 1,)``; ``second``: ``y``
        or ``rho`` (m).
    """
    count = kx.shape[0]
    polar = ispec[POLAR] != 0
    radius = fspec[REFERENCE_RADIUS]
    cx = np.empty(count)
    cy = np.empty(count)
    if polar:
        turns = 0.0
        previous = 0.0
        for i in range(count):
            angle = math.atan2(ky[i], kx[i])
            if i > 0:
                turns += np.rint((angle - previous) / TWO_PI)
            previous = angle
            cx[i] = radius * (angle - TWO_PI * turns)
            cy[i] = math.sqrt(kx[i] * kx[i] + ky[i] * ky[i])
    else:
        cx[:] = kx
        cy[:] = ky
    rows = weights.shape[0]
    for j in range(rows):
        sx = 0.0
        sy = 0.0
        for i in range(count):
            sx += weights[j, i] * cx[i]
            sy += weights[j, i] * cy[i]
        first[j] = sx
        second[j] = sy
    first[0], second[0] = cx[0], cy[0]
    first[rows - 1], second[rows - 1] = cx[count - 1], cy[count - 1]
    for end in range(2):
        if ispec[FLAT_START + end] == 0:
            continue
        a, b = (0, 1) if end == 0 else (count - 2, count - 1)
        if polar:
            tangent = cy[b] - cy[a]
            for j in range(rows):
                second[j] -= tangent * end_weights[end, j]
        else:
            px, py = (kx[0], ky[0]) if end == 0 else (kx[count - 1], ky[count - 1])
            norm = max(math.sqrt(px * px + py * py), 1e-300)
            ux, uy = px / norm, py / norm
            radial = (cx[b] - cx[a]) * ux + (cy[b] - cy[a]) * uy
            for j in range(rows):
                first[j] -= (radial * ux) * end_weights[end, j]
                second[j] -= (radial * uy) * end_weights[end, j]
    if polar:
        for j in range(rows):
            first[j] /= radius


@numba.njit(cache=True)
def wrap_into(angle: float, lower: float, upper: float) -> float:
    """:func:`trajga_ros.robot.two_link.kinematics.wrap_into` and its snap, for one angle (rad)."""
    base = lower - LIMIT_TOLERANCE
    shifted = base + np_mod(angle - base, TWO_PI)
    middle = 0.5 * (lower + upper)
    alternative = shifted - TWO_PI
    fits = shifted <= upper + LIMIT_TOLERANCE
    closer = abs(alternative - middle) < abs(shifted - middle)
    if angle >= base and angle <= upper + LIMIT_TOLERANCE:
        shifted = angle
    elif not (fits or not closer):
        shifted = alternative
    shifted = shifted + 0.0
    clipped = min(max(shifted, lower), upper)
    return clipped if abs(clipped - shifted) <= LIMIT_TOLERANCE else shifted


@numba.njit(cache=True)
def inverse(first: float, second: float, fspec: np.ndarray, ispec: np.ndarray
            ) -> tuple[float, float, float, float, float, float]:
    """
    Joint angles (rad) of one sample, NaN outside the annulus (``inverse_polar``, no snap).

    For a Cartesian sample ``theta1 = psi - beta`` is one arctangent of the rotated position.
    The links' directions come with the angles, from the same triangle without trigonometry:
    ``theta1 = psi - beta`` with ``(cos beta, sin beta) = (L1 + L2 cos theta2, L2 sin theta2)
    / |...|``, so ``cos theta1 = cos psi cos beta + sin psi sin beta`` and likewise; they equal
    ``cos(theta1)`` etc. to rounding (the collision check's inputs).

    :param first: ``x`` (m), or ``psi`` (rad) for a polar path.
    :param second: ``y`` (m), or ``rho`` (m) for a polar path.
    :return: ``(theta1, theta2, cos phi1, sin phi1, cos phi2, sin phi2)``, ``phi`` the links'
        absolute angles; all NaN when unreachable.
    """
    polar = ispec[POLAR] != 0
    if polar:
        psi, rho = first, second
        cos_psi, sin_psi = math.cos(psi), math.sin(psi)
    else:
        rho = math.sqrt(first * first + second * second)
        cos_psi, sin_psi = 1.0, 0.0
    l1, l2 = fspec[L1], fspec[L2]
    cos2 = (rho * rho - (l1 * l1 + l2 * l2)) / (2.0 * l1 * l2)
    if abs(cos2) > 1.0 + 1e-12:
        return np.nan, np.nan, np.nan, np.nan, np.nan, np.nan
    cos2 = min(max(cos2, -1.0), 1.0)
    theta2 = math.acos(cos2)
    sin2 = math.sqrt(1.0 - cos2 * cos2)
    if ispec[ELBOW_UP] != 0:
        theta2, sin2 = -theta2, -sin2
    a, b = l1 + l2 * cos2, l2 * sin2
    h = math.sqrt(a * a + b * b)
    if polar or rho * h == 0.0:
        cos_beta, sin_beta = (a / h, b / h) if h > 0.0 else (1.0, 0.0)
        cos1 = cos_psi * cos_beta + sin_psi * sin_beta
        sin1 = sin_psi * cos_beta - cos_psi * sin_beta
        theta1 = (psi if polar else math.atan2(second, first)) - math.atan2(b, a)
    else:
        # psi - beta from the position turned by -beta: one arctangent, in [-pi, pi] as the
        # reference's wrap below leaves it, and its cosine and sine with one division.
        along, across = first * a + second * b, second * a - first * b
        theta1 = math.atan2(across, along)
        scale = 1.0 / (rho * h)
        cos1, sin1 = along * scale, across * scale
    cos12, sin12 = cos1 * cos2 - sin1 * sin2, sin1 * cos2 + cos1 * sin2
    lower, upper = fspec[LOWER1], fspec[UPPER1]
    if ispec[NARROW] != 0:
        theta1 = theta1 - TWO_PI * np.rint(theta1 / TWO_PI)
        if theta1 < lower - LIMIT_TOLERANCE and theta1 <= LIMIT_TOLERANCE - np.pi:
            theta1 = theta1 + TWO_PI
    else:
        theta1 = wrap_into(theta1, lower, upper)
    return theta1, theta2, cos1, sin1, cos12, sin12


@numba.njit(cache=True)
def unwrap(angles: np.ndarray) -> None:
    """:func:`numpy.unwrap` (period 2 pi) of one joint's finite samples, in place."""
    correction = 0.0
    previous = angles[0]
    for i in range(1, angles.shape[0]):
        current = angles[i]
        step = current - previous
        wrapped = np_mod(step + np.pi, TWO_PI) - np.pi
        if wrapped == -np.pi and step > 0.0:
            wrapped = np.pi
        if abs(step) >= np.pi:
            correction += wrapped - step
        angles[i] = current + correction
        previous = current


@numba.njit(cache=True)
def joint_path(first: np.ndarray, second: np.ndarray, fspec: np.ndarray, ispec: np.ndarray,
               q1: np.ndarray, q2: np.ndarray, valid: np.ndarray, trig: np.ndarray) -> None:
    """
    Joint path of sampled positions (``PathModel.joint_paths`` for one candidate).

    :param q1: out: joint 1 (rad), shape ``(steps + 1,)``; ``q2`` joint 2; NaN where
        unreachable unless joint 1 is unwrapped (the start configuration stands in there).
    :param valid: out: reachable and within the limits (and, with a target turn, ending on it).
    :param trig: out: ``cos phi1, sin phi1, cos phi2, sin phi2`` of the links' absolute angles
        at every sample, shape ``(4, steps + 1)``.
    """
    n = first.shape[0]
    start1, start2 = fspec[Q_START1], fspec[Q_START2]
    start_trig = (math.cos(start1), math.sin(start1), math.cos(start1 + start2),
                  math.sin(start1 + start2))
    for j in range(n):
        if j == 0:
            q1[j], q2[j] = start1, start2
            trig[0, j], trig[1, j], trig[2, j], trig[3, j] = start_trig
        else:
            q1[j], q2[j], trig[0, j], trig[1, j], trig[2, j], trig[3, j] = inverse(
                first[j], second[j], fspec, ispec)
        valid[j] = not math.isnan(q1[j])
    if ispec[UNWRAP] != 0:
        for j in range(n):
            if not valid[j]:
                q1[j], q2[j] = start1, start2
                trig[0, j], trig[1, j], trig[2, j], trig[3, j] = start_trig
        unwrap(q1)
        unwrap(q2)
        shift1, shift2 = start1 - q1[0], start2 - q2[0]
        for j in range(n):
            q1[j] += shift1
            q2[j] += shift2
    for j in range(n):
        if valid[j]:
            valid[j] = (q1[j] >= fspec[LOWER1] - LIMIT_TOLERANCE
                        and q1[j] <= fspec[UPPER1] + LIMIT_TOLERANCE
                        and q2[j] >= fspec[LOWER2] - LIMIT_TOLERANCE
                        and q2[j] <= fspec[UPPER2] + LIMIT_TOLERANCE)
    if ispec[HAS_TARGET] != 0:
        valid[n - 1] = valid[n - 1] and abs(q1[n - 1] - fspec[Q_TARGET1]) < np.pi
