"""
Collision checking of planar serial arms against point obstacles, with a clearance.

A link ``j`` is the segment from joint ``j`` (base ``b_j``) along the unit vector
``u_j = (cos phi_j, sin phi_j)`` for ``L_j`` metres. An obstacle ``p`` is described in the link's
frame by ``s = u_j . (p - b_j)`` (along the link) and ``f = u_j x (p - b_j)`` (across it). The
link keeps the clearance ``c`` from ``p`` when ``|f| > c`` or ``s < -c`` or ``s > L_j + c``; this
is the exact distance test for ``c = 0`` and treats the capsule's rounded ends as square ones
(at most ``0.41 c`` too cautious) otherwise; a second look rounds them (below).

**Continuous check.** Between two samples the arm moves linearly in joint space, so every
``phi_i`` is linear in the interval parameter ``t`` in ``[0, 1]`` and

    f(t) = r sin(alpha - phi_j) - sum_{i<j} L_i sin(phi_i - phi_j)

(``p = r (cos alpha, sin alpha)``) has ``|f''| <= M = r dphi_j^2 + sum_{i<j} L_i (dphi_i -
dphi_j)^2``, and so has ``s``. Each therefore stays within ``M / 8`` of the straight line between
its end values, which certifies a whole interval from its two ends: a link that sweeps over a
point between two samples changes the sign of ``f`` while ``s`` stays on the link, and is caught.
An interval that cannot be certified counts as a collision: the check is conservative, never
optimistic. An interval the test above cannot certify is looked at again with the link's ends
rounded: an obstacle beyond the tip all along (``s > L_j`` within the slack) keeps its distance
to the tip, whose path stays within ``M_tip / 8`` of its chord (``|P''| <= sum L_i dphi_i^2``),
and likewise behind the base; so a large clearance is not held to square ends. Long intervals
(few steps) can then be halved (``subdivisions``): the slack ``M / 8`` falls fourfold with each
halving, and an interval proven to collide (an end within the clearance, or a point that
changes side of a link while it stays on the link) is not halved. This goes beyond the
paper, which checks link 2 at the samples only (eq. 1).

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
from trajga_ros.robot.two_link.kinematics import absolute_angles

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
                               margin: float = 0.0, subdivisions: int = 0,
                               second_look: bool = True) -> BoolArray:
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
    :param subdivisions: how many times an interval the certificate cannot certify, and that is
        not proven to collide, is halved and its halves certified (the same motion: the
        certificate's slack shrinks with the square of the motion); 0 rejects it after the
        second look with rounded ends (which is skipped for a clearance of 0).
    :param second_look: False skips the second look when ``subdivisions`` is 0 (a cheaper,
        more cautious check).
    :return: boolean array of shape ``(..., steps)``: True where the interval is certified
        collision-free for every link and obstacle (NaN angles are never certified).
    :raises trajga_ros.core.validate.FieldError: when the first axis of ``q_path`` is not one
        per link.
    """
    lengths = np.asarray(link_lengths, dtype=float)
    q_path = validate.joint_axis_first(q_path, 'q_path', len(lengths))
    c = scene.clearance + margin
    safe, _ = _verdicts(q_path, lengths, scene.obstacles, c, False)
    # The second look gains at most 0.41 (clearance + margin) without halving: worth its time
    # only with a clearance (the margin alone is a few mm).
    if len(scene.obstacles) and (subdivisions > 0 or (second_look and scene.clearance > 0)) \
            and not safe.all():
        safe = _subdivide(q_path, safe, lengths, scene.obstacles, c, subdivisions)
    return safe


def _subdivide(q_path: FloatArray, safe: BoolArray, lengths: FloatArray, obstacles: FloatArray,
               c: float, depth: int) -> BoolArray:
    """Look again at the uncertified intervals, then halve them up to ``depth`` times."""
    finite = np.all(np.isfinite(q_path), axis=0)
    where = np.nonzero(~safe & finite[..., 1:] & finite[..., :-1])
    ends = [q_path[..., :-1][(slice(None),) + where], q_path[..., 1:][(slice(None),) + where]]
    free, hit = _verdicts(np.stack(ends, axis=-1), lengths, obstacles, c, True)
    dead = hit[:, 0].copy()
    owner = np.flatnonzero(~dead & ~free[:, 0])
    a, b = ends[0][:, owner], ends[1][:, owner]
    for _ in range(depth):
        if len(owner) == 0:
            break
        middle = 0.5 * (a + b)
        free, hit = _verdicts(np.stack([a, middle, b], axis=-1), lengths, obstacles, c, True)
        dead[owner[hit.any(axis=-1)]] = True
        first, second = ~free[:, 0], ~free[:, 1]
        owner = np.concatenate([owner[first], owner[second]])
        a = np.concatenate([a[:, first], middle[:, second]], axis=1)
        b = np.concatenate([middle[:, first], b[:, second]], axis=1)
        alive = ~dead[owner]
        owner, a, b = owner[alive], a[:, alive], b[:, alive]
    certified = ~dead
    certified[owner] = False
    if depth == 0:
        certified[~free[:, 0]] = False
    safe = safe.copy()
    safe[where] = certified
    return safe


def _verdicts(q_path: FloatArray, lengths: FloatArray, obstacles: FloatArray, c: float,
              with_hits: bool) -> tuple[BoolArray, BoolArray | None]:
    """
    Certify intervals (the module docstring) and, optionally, prove collisions.

    An interval is *proven* to come within ``c`` of an obstacle when an end does, or when the
    obstacle changes side of a link (``f`` changes sign) while ``s`` stays on the link all
    along (within ``M / 8`` of its chord): ``f = 0`` then happens with the point on the link.

    :return: ``(certified, proven)``, each of shape ``(..., steps)``; ``proven`` is None
        without ``with_hits``.
    """
    # The absolute link angles; a running sum over a short first axis, unrolled, is several
    # times faster than np.cumsum along it.
    phi = q_path.copy()
    for j in range(1, len(phi)):
        phi[j] += phi[j - 1]
    safe = np.isfinite(phi[-1, ..., 1:] + phi[-1, ..., :-1])
    hit = np.zeros(safe.shape, dtype=bool) if with_hits else None
    if len(obstacles) == 0:
        return safe, hit
    cos, sin = np.cos(phi), np.sin(phi)
    dphi = np.diff(phi, axis=-1)
    radii = np.hypot(*obstacles.T)
    extra = (1,) * (phi.ndim - 1)
    base_x = np.zeros(phi.shape[1:])
    base_y = np.zeros(phi.shape[1:])
    for j, length in enumerate(lengths):
        tip_x, tip_y = base_x + length * cos[j], base_y + length * sin[j]
        # Link j cannot come near an obstacle farther from the base than the chain up to its
        # tip: skipping those halves the work for the paper's cases (all beyond link 1).
        near = np.flatnonzero(radii <= lengths[:j + 1].sum() + c)
        block = max(1, CHUNK_ELEMENTS // max(1, phi[0].size))
        for first in range(0, len(near), block):
            chosen = near[first:first + block]
            ox, oy = (v.reshape((-1,) + extra) for v in obstacles[chosen].T)
            dx, dy = ox - base_x, oy - base_y
            along = cos[j] * dx + sin[j] * dy
            across = cos[j] * dy - sin[j] * dx
            # Each coordinate stays within M / 8 of its chord over the interval.
            slack = curvature_bound(dphi, lengths, radii[chosen], j) / 8.0
            reach = c + slack
            size = np.abs(across)
            lowest = np.minimum(along[..., :-1], along[..., 1:])
            highest = np.maximum(along[..., :-1], along[..., 1:])
            beside = (across[..., :-1] * across[..., 1:] > 0.0) \
                & (np.minimum(size[..., :-1], size[..., 1:]) > reach)
            if not with_hits:
                safe &= np.logical_and.reduce(beside | (highest < -reach)
                                              | (lowest > length + reach), axis=0)
            else:
                # The square ends, rounded: beyond the tip (or behind the base) the distance
                # is the one to that joint, whose path stays within M / 8 of its chord.
                past = (lowest - slack >= length) & (_chord_distance(
                    ox, oy, tip_x, tip_y) > c + _point_bound(dphi, lengths, j + 1) / 8.0)
                before = (highest + slack <= 0.0) & (_chord_distance(
                    ox, oy, base_x, base_y) > c + _point_bound(dphi, lengths, j) / 8.0)
                safe &= np.logical_and.reduce(beside | (highest < -reach) | past | before
                                              | (lowest > length + reach), axis=0)
                sweep = (across[..., :-1] * across[..., 1:] < 0.0) & (lowest - slack >= 0.0) \
                    & (highest + slack <= length)
                outside = np.maximum(np.maximum(-along, along - length), 0.0)
                close = np.hypot(outside, across) <= c
                hit |= np.logical_or.reduce(sweep | close[..., :-1] | close[..., 1:], axis=0)
        base_x, base_y = tip_x, tip_y
    return safe, hit


def _point_bound(dphi: FloatArray, lengths: FloatArray, joint: int) -> FloatArray:
    """Bound ``|P''|`` of joint ``joint`` (0: the base), ``sum_{i < joint} L_i dphi_i^2``."""
    bound = np.zeros(dphi.shape[1:])
    for i in range(joint):
        bound = bound + lengths[i] * dphi[i] ** 2
    return bound


def _chord_distance(ox: FloatArray, oy: FloatArray, x: FloatArray, y: FloatArray) -> FloatArray:
    """Distance from obstacles ``(o, ...)`` to the chords between consecutive samples."""
    ax, ay, ex, ey = x[..., :-1], y[..., :-1], np.diff(x, axis=-1), np.diff(y, axis=-1)
    dx, dy = ox - ax, oy - ay
    t = np.clip((dx * ex + dy * ey) / np.maximum(ex * ex + ey * ey, 1e-300), 0.0, 1.0)
    return np.hypot(dx - t * ex, dy - t * ey)
