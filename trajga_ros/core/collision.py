"""
Collision checking of planar serial arms against point obstacles, with a clearance.

A link ``j`` is the segment from joint ``j`` (base ``b_j``) along the unit vector
``u_j = (cos phi_j, sin phi_j)`` for ``L_j`` metres. An obstacle ``p`` is described in the link's
frame by ``s = u_j . (p - b_j)`` (along the link) and ``f = u_j x (p - b_j)`` (across it). The
link keeps the clearance ``c`` from ``p`` when ``|f| > c`` or ``s < -c`` or ``s > L_j + c``; this
is the exact distance test for ``c = 0`` and treats the capsule's rounded ends as square ones
(at most ``0.41 c`` too cautious) otherwise.

**Continuous check.** Between two samples the arm moves linearly in joint space, so every
``phi_i`` is linear in the interval parameter ``t`` in ``[0, 1]`` and

    f(t) = r sin(alpha - phi_j) - sum_{i<j} L_i sin(phi_i - phi_j)

(``p = r (cos alpha, sin alpha)``) has ``|f''| <= M = r dphi_j^2 + sum_{i<j} L_i (dphi_i -
dphi_j)^2``, and so has ``s``. Each therefore stays within ``M / 8`` of the straight line between
its end values, which certifies a whole interval from its two ends: a link that sweeps over a
point between two samples changes the sign of ``f`` while ``s`` stays on the link, and is caught.
An interval that cannot be certified counts as a collision: the check is conservative, never
optimistic. This goes beyond the paper, which checks link 2 at the samples only (eq. 1).
All functions are vectorised over batch dimensions: the configuration checks
(:func:`link_coordinates`, :func:`link_distances`, :func:`in_collision`) take the joint axis
last, ``(..., n)``; the continuous check, the planner's hot path, takes it first,
``(n, population, steps + 1)`` (:func:`interval_safety_axis_first`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.core import validate
from trajga_ros.core.kinematics import absolute_angles

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: Most elements (obstacles x candidates x samples) of one temporary array of the continuous
#: check: obstacles are taken in blocks of this size, so that thousands of them cost time, not
#: gigabytes (10,000 obstacles near the arm once took 1 GB for the default preset, 3 GB for the
#: paper's). 2 MB per float array; the paper's cases (a few obstacles) fit in one block.
CHUNK_ELEMENTS = 1 << 18


@dataclass(frozen=True)
class Scene:
    """
    Point obstacles and the clearance every link keeps from them.

    :param obstacles: obstacle positions (m), shape ``(n, 2)``; may be empty.
    :param clearance: minimum distance (m) between any link and any obstacle, ``>= 0``.
    """

    obstacles: FloatArray
    clearance: float = 0.0

    def __post_init__(self) -> None:
        obstacles = np.asarray(self.obstacles, dtype=float)
        if obstacles.size % 2:
            raise validate.FieldError('obstacles', 'must be a list of [x, y] pairs', obstacles)
        # Any array of (x, y) pairs, flat or nested, is read row by row.
        obstacles = obstacles.reshape(-1, 2) if obstacles.size else np.zeros((0, 2))
        object.__setattr__(self, 'obstacles', validate.points(obstacles, 'obstacles'))
        object.__setattr__(self, 'clearance', validate.non_negative(self.clearance, 'clearance'))

    def relevant_to(self, reach: float) -> 'Scene':
        """
        Return the scene without the obstacles that no link can come near.

        :param reach: radius (m) of the disc the arm can sweep (``R1 = L1 + L2``).
        :return: a scene with only the obstacles closer than ``reach + clearance`` to the base.
        """
        keep = np.hypot(*self.obstacles.T) <= reach + self.clearance
        return Scene(self.obstacles[keep], self.clearance)


def link_coordinates(q: ArrayLike, link_lengths: ArrayLike,
                     obstacles: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """
    Obstacle coordinates in every link's frame.

    :param q: joint angles (rad), shape ``(..., n)``.
    :param link_lengths: link lengths (m), shape ``(n,)``.
    :param obstacles: obstacle positions (m), shape ``(o, 2)``.
    :return: ``(s, f)``, each of shape ``(..., n, o)``: the distance (m) along link ``j`` from
        its base to the obstacle's projection, and the signed distance across the link.
    """
    phi = absolute_angles(q)
    lengths = np.asarray(link_lengths, dtype=float)
    cos, sin = np.cos(phi), np.sin(phi)
    # Base of link j: the sum of the earlier links' vectors.
    bx = np.cumsum(lengths * cos, axis=-1) - lengths * cos
    by = np.cumsum(lengths * sin, axis=-1) - lengths * sin
    obstacles = np.asarray(obstacles, dtype=float)
    dx = obstacles[:, 0] - bx[..., None]
    dy = obstacles[:, 1] - by[..., None]
    cos, sin = cos[..., None], sin[..., None]
    return cos * dx + sin * dy, cos * dy - sin * dx


def link_distances(q: ArrayLike, link_lengths: ArrayLike, obstacles: ArrayLike) -> FloatArray:
    """
    Exact distance from every link segment to every obstacle.

    :param q: joint angles (rad), shape ``(..., n)``.
    :param link_lengths: link lengths (m), shape ``(n,)``.
    :param obstacles: obstacle positions (m), shape ``(o, 2)``.
    :return: distances (m), shape ``(..., n, o)``.
    """
    s, f = link_coordinates(q, link_lengths, obstacles)
    lengths = np.asarray(link_lengths, dtype=float)[:, None]
    beyond = np.where(s < 0.0, s, np.where(s > lengths, s - lengths, 0.0))
    return np.hypot(beyond, f)


def in_collision(q: ArrayLike, link_lengths: ArrayLike, scene: Scene) -> BoolArray:
    """
    Tell where some link is within the clearance of an obstacle (at the configuration).

    :param q: joint angles (rad), shape ``(..., n)``.
    :return: boolean array of shape ``(...)``.
    """
    if len(scene.obstacles) == 0:
        return np.zeros(np.shape(q)[:-1], dtype=bool)
    distances = link_distances(q, link_lengths, scene.obstacles)
    return np.any(distances <= scene.clearance, axis=(-2, -1))


def curvature_bound(dphi: ArrayLike, link_lengths: ArrayLike, radii: ArrayLike,
                    link: int) -> FloatArray:
    """
    Bound ``M`` on ``|f''|`` and ``|s''|`` of one link over an interval of linear joint motion.

    ``M_j = r dphi_j^2 + sum_{i<j} L_i (dphi_i - dphi_j)^2`` (see the module docstring).

    :param dphi: change of every link angle over the interval (rad), link axis first: shape
        ``(n, ...)``.
    :param link_lengths: link lengths (m), shape ``(n,)``.
    :param radii: obstacle distances from the base (m), shape ``(o,)``.
    :param link: the link ``j`` (0 is the one at the base).
    :return: bounds (m), obstacle axis first: shape ``(o, ...)``.
    """
    dphi = np.asarray(dphi, dtype=float)
    lengths = np.asarray(link_lengths, dtype=float)
    chain = np.zeros(dphi.shape[1:])
    for i in range(link):
        chain = chain + lengths[i] * (dphi[i] - dphi[link]) ** 2
    radii = np.asarray(radii, dtype=float).reshape((-1,) + (1,) * chain.ndim)
    return radii * dphi[link] ** 2 + chain


def interval_safety_axis_first(q_path: ArrayLike, link_lengths: ArrayLike, scene: Scene,
                               margin: float = 0.0) -> BoolArray:
    """
    Certify every interval of joint-space polylines as collision-free (the continuous check).

    The joint axis comes first: joint-first and obstacle-first layouts keep the innermost axis
    long and contiguous, which is several times faster in numpy than broadcasting over, or
    reducing along, a short last axis; this is the GA's hot path.

    :param q_path: joint angles (rad) at the samples, shape ``(n, ..., steps + 1)``; the arm
        moves linearly in joint space between consecutive samples.
    :param link_lengths: link lengths (m), shape ``(n,)``.
    :param scene: the obstacles and clearance.
    :param margin: extra distance (m) added to the clearance, for numerical safety.
    :return: boolean array of shape ``(..., steps)``: True where the interval is certified
        collision-free for every link and obstacle (NaN angles are never certified).
    :raises trajga_ros.core.validate.FieldError: when the first axis of ``q_path`` is not one
        per link.
    """
    lengths = np.asarray(link_lengths, dtype=float)
    q_path = validate.joint_axis_first(q_path, 'q_path', len(lengths))
    # The absolute link angles; a running sum over a short first axis, unrolled, is several
    # times faster than np.cumsum along it.
    phi = q_path.copy()
    for j in range(1, len(phi)):
        phi[j] += phi[j - 1]
    safe = np.isfinite(phi[-1, ..., 1:] + phi[-1, ..., :-1])
    if len(scene.obstacles) == 0:
        return safe
    cos, sin = np.cos(phi), np.sin(phi)
    dphi = np.diff(phi, axis=-1)
    radii = np.hypot(*scene.obstacles.T)
    c = scene.clearance + margin
    extra = (1,) * (phi.ndim - 1)
    base_x = np.zeros(phi.shape[1:])
    base_y = np.zeros(phi.shape[1:])
    for j, length in enumerate(lengths):
        # Link j cannot come near an obstacle farther from the base than the chain up to its
        # tip: skipping those halves the work for the paper's cases (all beyond link 1).
        near = np.flatnonzero(radii <= lengths[:j + 1].sum() + c)
        block = max(1, CHUNK_ELEMENTS // max(1, phi[0].size))
        for first in range(0, len(near), block):
            chosen = near[first:first + block]
            ox, oy = (v.reshape((-1,) + extra) for v in scene.obstacles[chosen].T)
            dx, dy = ox - base_x, oy - base_y
            along = cos[j] * dx + sin[j] * dy
            across = cos[j] * dy - sin[j] * dx
            # Each coordinate stays within M / 8 of its chord over the interval.
            reach = c + curvature_bound(dphi, lengths, radii[chosen], j) / 8.0
            size = np.abs(across)
            beside = (across[..., :-1] * across[..., 1:] > 0.0) \
                & (np.minimum(size[..., :-1], size[..., 1:]) > reach)
            behind = np.maximum(along[..., :-1], along[..., 1:]) < -reach
            beyond = np.minimum(along[..., :-1], along[..., 1:]) > length + reach
            safe &= np.logical_and.reduce(beside | behind | beyond, axis=0)
        base_x = base_x + length * cos[j]
        base_y = base_y + length * sin[j]
    return safe
