"""
The joint grid's edges certified in one call (:func:`trajga_ros.planning.cspace.certified_edges`).

Every edge of the grid is a straight motion between two neighbouring nodes, one interval of a
two-sample joint path; :func:`trajga_ros.fast.population.certify_paths` would certify each
as a path of its own (the links' directions of both ends, scratch arrays, per edge). Here the
links' directions and every obstacle's coordinates in each link's frame are computed once per
node, and each edge's first look (:func:`trajga_ros.fast.certify.first_look`, the slack
``M / 8``) reads them; an edge it refuses gets the second look with rounded link ends
(:func:`trajga_ros.fast.certify.certify_interval`, no halving), as the reference with
``subdivisions=0``. The same arithmetic in the same order: the same verdicts. Angles in
radians, lengths in metres.
"""

from __future__ import annotations

import math

import numba
import numpy as np
from trajga_ros.fast.certify import certify_interval


@numba.njit(cache=True)
def _frames(axis1: np.ndarray, axis2: np.ndarray, lengths: np.ndarray,
            obstacles: np.ndarray) -> np.ndarray:
    """
    Every obstacle in every link's frame at every node: ``(along, across)`` (m).

    :return: shape ``(n1, n2, 2 links, o, 2)``, as :func:`~trajga_ros.fast.certify.first_look`
        computes them from :func:`~trajga_ros.fast.certify.directions`.
    """
    n1, n2, count = axis1.shape[0], axis2.shape[0], obstacles.shape[0]
    l1 = lengths[0]
    out = np.empty((n1, n2, 2, count, 2))
    for i in range(n1):
        q1 = axis1[i]
        cos1, sin1 = math.cos(q1), math.sin(q1)
        for j in range(n2):
            phi2 = q1 + axis2[j]
            cos2, sin2 = math.cos(phi2), math.sin(phi2)
            for link in range(2):
                if link == 0:
                    cos, sin, bx, by = cos1, sin1, 0.0, 0.0
                else:
                    cos, sin, bx, by = cos2, sin2, l1 * cos1, l1 * sin1
                for o in range(count):
                    dx, dy = obstacles[o, 0] - bx, obstacles[o, 1] - by
                    out[i, j, link, o, 0] = cos * dx + sin * dy
                    out[i, j, link, o, 1] = cos * dy - sin * dx
    return out


@numba.njit(cache=True)
def _edge(frames: np.ndarray, i: int, j: int, k: int, m: int, a1: float, a2: float,
          b1: float, b2: float, lengths: np.ndarray, obstacles: np.ndarray,
          radii: np.ndarray, c: float, second: bool) -> bool:
    """Certify the motion from node ``(i, j)`` at ``(a1, a2)`` to ``(k, m)`` at ``(b1, b2)``."""
    if not math.isfinite((b1 + b2) + (a1 + a2)):
        return False
    l1 = lengths[0]
    d1 = b1 - a1
    clear = True
    for link in range(2):
        length = lengths[link]
        far = l1 + c if link == 0 else l1 + lengths[1] + c
        if link == 0:
            motion, chain = d1 ** 2, 0.0
        else:
            dj = (b1 + b2) - (a1 + a2)
            motion, chain = dj ** 2, l1 * (d1 - dj) ** 2
        for o in range(obstacles.shape[0]):
            radius = radii[o]
            if radius > far:
                continue
            reach = c + (radius * motion + chain) / 8.0
            p0, p1 = frames[i, j, link, o, 0], frames[k, m, link, o, 0]
            c0, c1 = frames[i, j, link, o, 1], frames[k, m, link, o, 1]
            beside = (c0 * c1 > 0.0) & (min(abs(c0), abs(c1)) > reach)
            if not (beside | (max(p0, p1) < -reach) | (min(p0, p1) > length + reach)):
                clear = False
                break
        if not clear:
            break
    if clear:
        return True
    if not second:
        return False
    return certify_interval(a1, a2, b1, b2, lengths, obstacles, radii, c, 0)


@numba.njit(cache=True, nogil=True)
def certify_grid(axis1: np.ndarray, axis2: np.ndarray, lengths: np.ndarray,
                 obstacles: np.ndarray, radii: np.ndarray, clearance: float, margin: float,
                 second_look: bool) -> tuple[np.ndarray, np.ndarray]:
    """
    Certify every edge of the grid ``axis1 x axis2`` (rad) against the obstacles (m).

    :param radii: the obstacles' distances from the base (m).
    :param second_look: whether a refused edge gets the look with rounded link ends (only with
        a clearance, as :func:`~trajga_ros.fast.certify.certify`).
    :return: ``(along joint 1, along joint 2)``, shapes ``(n1 - 1, n2)`` and ``(n1, n2 - 1)``.
    """
    n1, n2 = axis1.shape[0], axis2.shape[0]
    ok1 = np.ones((max(n1 - 1, 0), n2), dtype=np.bool_)
    ok2 = np.ones((n1, max(n2 - 1, 0)), dtype=np.bool_)
    c = clearance + margin
    second = second_look and clearance > 0.0
    frames = _frames(axis1, axis2, lengths, obstacles)
    for i in range(n1):
        for j in range(n2):
            if i + 1 < n1:
                ok1[i, j] = _edge(frames, i, j, i + 1, j, axis1[i], axis2[j], axis1[i + 1],
                                  axis2[j], lengths, obstacles, radii, c, second)
            if j + 1 < n2:
                ok2[i, j] = _edge(frames, i, j, i, j + 1, axis1[i], axis2[j], axis1[i],
                                  axis2[j + 1], lengths, obstacles, radii, c, second)
    return ok1, ok2


def warm_up() -> None:
    """Compile (or load) the kernel with the argument types the planner passes."""
    axis = np.linspace(-1.0, 1.0, 3)
    obstacles = np.array([[0.5, 1.2]])
    certify_grid(axis, axis, np.array([1.0, 1.0]), obstacles, np.hypot(obstacles[:, 0],
                                                                        obstacles[:, 1]),
                 0.05, 0.0, True)
