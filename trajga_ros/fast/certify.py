"""
The continuous collision certificate, compiled, for one two-link joint path at a time.

The same tests as :func:`~trajga_ros.robot.two_link.collision.interval_safety_axis_first` (its
module docstring has the argument): each interval between two samples is certified from its ends
for both links against every obstacle near enough, with the slack ``M / 8``,
``M_j = r dphi_j^2 + sum_{i<j} L_i (dphi_i - dphi_j)^2``; an interval that fails is looked at
again with the links' ends rounded (``M_tip / 8``, ``|P''| <= sum L_i dphi_i^2``) and halved up
to ``subdivisions`` times, unless an end is within the clearance or a point crosses a link while
it stays on it (proven collisions). The reference halves breadth first over a whole population;
here every interval is followed depth first and given up at its first failure, which decides
the same. Angles in radians, lengths in metres.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def _chord_distance(ox: float, oy: float, ax: float, ay: float, bx: float, by: float) -> float:
    """Distance (m) from an obstacle to the chord from ``a`` to ``b``."""
    ex, ey = bx - ax, by - ay
    dx, dy = ox - ax, oy - ay
    t = (dx * ex + dy * ey) / max(ex * ex + ey * ey, 1e-300)
    t = min(max(t, 0.0), 1.0)
    return math.hypot(dx - t * ex, dy - t * ey)


@numba.njit(cache=True)
def look(a1: float, a2: float, b1: float, b2: float, lengths: np.ndarray,
         obstacles: np.ndarray, radii: np.ndarray, c: float) -> tuple[bool, bool]:
    """
    Certify one interval with rounded link ends, and prove a collision (``_verdicts``).

    :param a1: joint 1 (rad) at the interval's start; ``a2`` joint 2; ``b1``, ``b2`` at its end.
    :param c: clearance plus margin (m).
    :return: ``(certified, proven)``; a proven collision stops the look early.
    """
    l1, l2 = lengths[0], lengths[1]
    pa1, pb1 = a1, b1
    pa2, pb2 = a1 + a2, b1 + b2
    d1, d2 = pb1 - pa1, pb2 - pa2
    free = math.isfinite(pb2 + pa2)
    ca1, sa1, cb1, sb1 = math.cos(pa1), math.sin(pa1), math.cos(pb1), math.sin(pb1)
    ca2, sa2, cb2, sb2 = math.cos(pa2), math.sin(pa2), math.cos(pb2), math.sin(pb2)
    for j in range(2):
        if j == 0:
            length, chain, far = l1, 0.0, l1 + c
            bax, bay, bbx, bby = 0.0, 0.0, 0.0, 0.0
            cosa, sina, cosb, sinb, dj = ca1, sa1, cb1, sb1, d1
            base_bound, tip_bound = 0.0, l1 * d1 ** 2
        else:
            length, chain, far = l2, l1 * (d1 - d2) ** 2, l1 + l2 + c
            bax, bay, bbx, bby = l1 * ca1, l1 * sa1, l1 * cb1, l1 * sb1
            cosa, sina, cosb, sinb, dj = ca2, sa2, cb2, sb2, d2
            base_bound = l1 * d1 ** 2
            tip_bound = base_bound + l2 * d2 ** 2
        tax, tay = bax + length * cosa, bay + length * sina
        tbx, tby = bbx + length * cosb, bby + length * sinb
        for o in range(obstacles.shape[0]):
            if radii[o] > far:
                continue
            ox, oy = obstacles[o, 0], obstacles[o, 1]
            dxa, dya, dxb, dyb = ox - bax, oy - bay, ox - bbx, oy - bby
            along_a = cosa * dxa + sina * dya
            along_b = cosb * dxb + sinb * dyb
            across_a = cosa * dya - sina * dxa
            across_b = cosb * dyb - sinb * dxb
            slack = (radii[o] * dj ** 2 + chain) / 8.0
            reach = c + slack
            lowest, highest = min(along_a, along_b), max(along_a, along_b)
            for along, across in ((along_a, across_a), (along_b, across_b)):
                outside = max(max(-along, along - length), 0.0)
                if math.hypot(outside, across) <= c:
                    return False, True
            if across_a * across_b < 0.0 and lowest - slack >= 0.0 \
                    and highest + slack <= length:
                return False, True
            if not free:
                continue
            beside = across_a * across_b > 0.0 and min(abs(across_a), abs(across_b)) > reach
            if beside or highest < -reach or lowest > length + reach:
                continue
            if lowest - slack >= length and _chord_distance(
                    ox, oy, tax, tay, tbx, tby) > c + tip_bound / 8.0:
                continue
            if highest + slack <= 0.0 and _chord_distance(
                    ox, oy, bax, bay, bbx, bby) > c + base_bound / 8.0:
                continue
            free = False
    return free, False


@numba.njit(cache=True)
def certify_interval(a1: float, a2: float, b1: float, b2: float, lengths: np.ndarray,
                     obstacles: np.ndarray, radii: np.ndarray, c: float, depth: int) -> bool:
    """Second look at an interval the first one refused, then halving (``_subdivide``)."""
    free, hit = look(a1, a2, b1, b2, lengths, obstacles, radii, c)
    if hit:
        return False
    if free:
        return True
    if depth == 0:
        return False
    size = 2 * depth + 2
    stack = np.empty((size, 4))
    left = np.empty(size, dtype=np.int64)
    stack[0, 0], stack[0, 1], stack[0, 2], stack[0, 3] = a1, a2, b1, b2
    left[0] = depth
    top = 1
    while top > 0:
        top -= 1
        a1, a2, b1, b2 = stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3]
        remaining = left[top]
        m1, m2 = 0.5 * (a1 + b1), 0.5 * (a2 + b2)
        free1, hit1 = look(a1, a2, m1, m2, lengths, obstacles, radii, c)
        free2, hit2 = look(m1, m2, b1, b2, lengths, obstacles, radii, c)
        if hit1 or hit2 or ((not free1 or not free2) and remaining == 1):
            return False
        if not free1:
            stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3] = a1, a2, m1, m2
            left[top] = remaining - 1
            top += 1
        if not free2:
            stack[top, 0], stack[top, 1], stack[top, 2], stack[top, 3] = m1, m2, b1, b2
            left[top] = remaining - 1
            top += 1
    return True


@numba.njit(cache=True)
def directions(q1: np.ndarray, q2: np.ndarray, trig: np.ndarray) -> None:
    """Fill ``trig`` with ``cos phi1, sin phi1, cos phi2, sin phi2`` of joint path samples."""
    for i in range(q1.shape[0]):
        phi2 = q1[i] + q2[i]
        trig[0, i], trig[1, i] = math.cos(q1[i]), math.sin(q1[i])
        trig[2, i], trig[3, i] = math.cos(phi2), math.sin(phi2)


@numba.njit(cache=True)
def first_look(q1: np.ndarray, q2: np.ndarray, trig: np.ndarray, lengths: np.ndarray,
               obstacles: np.ndarray, radii: np.ndarray, c: float, safe: np.ndarray) -> None:
    """
    Certify every interval with square link ends (``_verdicts`` without hits).

    :param q1: joint 1 (rad) at the samples, shape ``(steps + 1,)``; ``q2`` joint 2.
    :param trig: the links' directions at the samples (:func:`directions`), ``(4, steps + 1)``.
    :param safe: out: certified, shape ``(steps,)``.
    """
    steps = q1.shape[0] - 1
    for i in range(steps):
        safe[i] = math.isfinite((q1[i + 1] + q2[i + 1]) + (q1[i] + q2[i]))
    if obstacles.shape[0] == 0:
        return
    # Per sample, the obstacle's coordinates in the link's frame; per interval, the link's
    # motion terms of the slack: loops without branches, which the compiler vectorises.
    along, across = np.empty(steps + 1), np.empty(steps + 1)
    motion, chain = np.empty(steps), np.empty(steps)
    l1 = lengths[0]
    for link in range(2):
        length = lengths[link]
        far = l1 + c if link == 0 else l1 + lengths[1] + c
        for i in range(steps):
            d1 = q1[i + 1] - q1[i]
            if link == 0:
                motion[i], chain[i] = d1 ** 2, 0.0
            else:
                dj = (q1[i + 1] + q2[i + 1]) - (q1[i] + q2[i])
                motion[i], chain[i] = dj ** 2, l1 * (d1 - dj) ** 2
        for o in range(obstacles.shape[0]):
            radius = radii[o]
            if radius > far:
                continue
            ox, oy = obstacles[o, 0], obstacles[o, 1]
            for i in range(steps + 1):
                if link == 0:
                    cos, sin, bx, by = trig[0, i], trig[1, i], 0.0, 0.0
                else:
                    cos, sin, bx, by = trig[2, i], trig[3, i], l1 * trig[0, i], l1 * trig[1, i]
                dx, dy = ox - bx, oy - by
                along[i] = cos * dx + sin * dy
                across[i] = cos * dy - sin * dx
            for i in range(steps):
                reach = c + (radius * motion[i] + chain[i]) / 8.0
                a0, a1, c0, c1 = along[i], along[i + 1], across[i], across[i + 1]
                beside = (c0 * c1 > 0.0) & (min(abs(c0), abs(c1)) > reach)
                clear = beside | (max(a0, a1) < -reach) | (min(a0, a1) > length + reach)
                safe[i] = safe[i] & clear


@numba.njit(cache=True)
def certify(q1: np.ndarray, q2: np.ndarray, trig: np.ndarray, lengths: np.ndarray,
            obstacles: np.ndarray,
            radii: np.ndarray, clearance: float, margin: float, depth: int, second_look: bool,
            safe: np.ndarray) -> None:
    """
    Run the continuous check of one joint path (``interval_safety_axis_first``).

    :param radii: the obstacles' distances from the base (m), ``hypot`` of ``obstacles``.
    :param clearance: the scene's clearance (m); ``margin`` is added to it.
    :param depth: how many times a refused interval may be halved.
    :param safe: out: certified intervals, shape ``(steps,)``.
    """
    c = clearance + margin
    first_look(q1, q2, trig, lengths, obstacles, radii, c, safe)
    if obstacles.shape[0] == 0 or not (depth > 0 or (second_look and clearance > 0)):
        return
    for i in range(safe.shape[0]):
        if safe[i]:
            continue
        if not (math.isfinite(q1[i]) and math.isfinite(q2[i]) and math.isfinite(q1[i + 1])
                and math.isfinite(q2[i + 1])):
            continue
        safe[i] = certify_interval(q1[i], q2[i], q1[i + 1], q2[i + 1], lengths, obstacles,
                                   radii, c, depth)
