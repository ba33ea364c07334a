"""
Kinematics of planar serial arms, vectorised over any leading array shape.

The planner only talks to an arm through :class:`PlanarArm`: forward kinematics of every joint,
inverse kinematics of the end-effector, joint limits and link lengths. :class:`TwoLinkArm` is the
arm of Tian & Collins (2004), Fig. 1: ``theta1`` is the angle of link 1 from +X, ``theta2`` the
angle of link 2 from the extension of link 1. Angles are in radians, lengths in metres.

**Limits with a tolerance.** A joint angle within :data:`LIMIT_TOLERANCE` of a limit counts as
inside (``-1.7e-16`` is inside ``[0, pi]``), and the inverse kinematics snaps such an angle onto
the limit and picks, among the angles ``theta1 + 2 pi n`` of the same pose, one inside the
limits when there is one (``pi``, not ``-pi``, for a joint limited to ``[0, pi]``).
:meth:`TwoLinkArm.representatives` lists all of them, for a joint 1 whose range spans more
than a turn.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import functools
import math
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.core import validate

# Angles (rad) this close outside a joint limit count as on it: rounding in the kinematics
# (``atan2`` gives ``-1.7e-16`` for a pose at ``theta1 = 0``) must not refuse a pose on a limit.
from trajga_ros.fast.interface import LIMIT_TOLERANCE

FloatArray = NDArray[np.float64]

#: The elbow branches of the inverse kinematics (see :class:`TwoLinkArm`).
ELBOWS = ('down', 'up')


class PlanarArm(Protocol):
    """
    What the planner needs of an arm whose links all move in the XY plane.

    A link ``j`` is the segment from joint ``j`` to joint ``j + 1`` (the last one ends at the
    end-effector); its absolute angle is the sum of the first ``j + 1`` joint angles.
    """

    link_lengths: FloatArray
    joint_limits: FloatArray

    @property
    def dof(self) -> int:
        """Number of joints."""

    def joint_positions(self, q: ArrayLike) -> FloatArray:
        """Positions of the base, every joint and the end-effector, shape ``(..., dof + 1, 2)``."""

    def forward(self, q: ArrayLike) -> FloatArray:
        """End-effector position, shape ``(..., 2)``."""

    def inverse(self, xy: ArrayLike) -> FloatArray:
        """Joint angles reaching ``xy`` (NaN where unreachable), shape ``(..., dof)``."""

    def inverse_axis_first(self, xy: ArrayLike, snap: bool = True) -> FloatArray:
        """:meth:`inverse` with the coordinate axis first: ``(2, ...)`` to ``(dof, ...)``."""

    def inverse_polar(self, psi: ArrayLike, rho: ArrayLike, snap: bool = True) -> FloatArray:
        """Joint angles reaching the polar position ``(psi, rho)``, shape ``(dof, ...)``."""

    def within_limits(self, q: ArrayLike) -> NDArray[np.bool_]:
        """Tell where every joint is inside its limits."""

    def within_limits_axis_first(self, q: ArrayLike) -> NDArray[np.bool_]:
        """:meth:`within_limits` with the joint axis first: ``(dof, ...)``."""


def absolute_angles(q: ArrayLike) -> FloatArray:
    """
    Absolute angle of each link: the cumulative sum of the joint angles.

    :param q: joint angles (rad), shape ``(..., dof)``.
    :return: link angles from +X (rad), shape ``(..., dof)``.
    """
    return np.cumsum(np.asarray(q, dtype=float), axis=-1)


@dataclass(frozen=True)
class TwoLinkArm:
    """
    The two-link planar arm of the paper (Fig. 1), base at the origin.

    :param link_lengths: ``(L1, L2)`` in metres, both positive.
    :param joint_limits: ``[[lo1, hi1], [lo2, hi2]]`` in radians, ``lo < hi``.
    :param elbow: ``'down'`` selects ``theta2 >= 0`` in the inverse kinematics (the upper half of
        the paper's joint space, Fig. 2), ``'up'`` selects ``theta2 <= 0``.
    """

    link_lengths: FloatArray = field(default_factory=lambda: np.array([1.0, 1.0]))
    joint_limits: FloatArray = field(
        default_factory=lambda: np.array([[0.0, np.pi], [0.0, np.pi]]))
    elbow: str = 'down'

    def __post_init__(self) -> None:
        lengths = validate.numbers(self.link_lengths, 'link_lengths', 2, low=0.0, open_low=True)
        limits = validate.ordered_pairs(self.joint_limits, 'joint_limits', 2,
                                        'a [lower, upper] pair (rad) for each of the 2 joints')
        validate.choice(self.elbow, 'elbow', ELBOWS)
        object.__setattr__(self, 'link_lengths', lengths)
        object.__setattr__(self, 'joint_limits', limits)

    @property
    def dof(self) -> int:
        """Number of joints (2)."""
        return 2

    @property
    def outer_radius(self) -> float:
        """Radius R1 = L1 + L2 of the reachable annulus (m)."""
        return float(self.link_lengths.sum())

    @property
    def inner_radius(self) -> float:
        """Radius R3 = |L1 - L2| of the reachable annulus (m)."""
        return float(abs(self.link_lengths[0] - self.link_lengths[1]))

    def joint_positions(self, q: ArrayLike) -> FloatArray:
        """
        Compute base, elbow and end-effector positions (forward kinematics of every joint).

        :param q: joint angles (rad), shape ``(..., 2)``.
        :return: positions (m), shape ``(..., 3, 2)``; index 0 is the base at the origin.
        """
        phi = absolute_angles(q)
        steps = self.link_lengths[:, None] * np.stack([np.cos(phi), np.sin(phi)], axis=-1)
        points = np.cumsum(steps, axis=-2)
        base = np.zeros(points.shape[:-2] + (1, 2))
        return np.concatenate([base, points], axis=-2)

    def forward(self, q: ArrayLike) -> FloatArray:
        """
        End-effector position, ``x = L1 cos t1 + L2 cos(t1 + t2)`` and likewise for ``y``.

        :param q: joint angles (rad), shape ``(..., 2)``.
        :return: end-effector position (m), shape ``(..., 2)``.
        """
        q = np.asarray(q, dtype=float)
        l1, l2 = self.link_lengths
        t1 = q[..., 0]
        t12 = t1 + q[..., 1]
        return np.stack([l1 * np.cos(t1) + l2 * np.cos(t12),
                         l1 * np.sin(t1) + l2 * np.sin(t12)], axis=-1)

    def inverse(self, xy: ArrayLike) -> FloatArray:
        """
        Closed-form inverse kinematics on the configured elbow branch.

        :param xy: end-effector positions (m), shape ``(..., 2)``.
        :return: joint angles (rad), shape ``(..., 2)``; see :meth:`inverse_axis_first`.
        """
        xy = np.moveaxis(np.asarray(xy, dtype=float), -1, 0)
        return np.moveaxis(self.inverse_axis_first(xy), 0, -1)

    def inverse_axis_first(self, xy: ArrayLike, snap: bool = True) -> FloatArray:
        """
        Inverse kinematics with the coordinate axis first (the planner's hot path).

        ``theta2 = +-acos((r^2 - L1^2 - L2^2) / (2 L1 L2))`` and
        ``theta1 = atan2(y, x) - atan2(L2 sin theta2, L1 + L2 cos theta2)``.

        :param xy: end-effector positions (m), shape ``(2, ...)``.
        :return: joint angles (rad), shape ``(2, ...)``; see :meth:`inverse_polar`.
        """
        x, y = np.asarray(xy, dtype=float)
        return self.inverse_polar(np.arctan2(y, x), np.sqrt(x * x + y * y), snap)

    def inverse_polar(self, psi: ArrayLike, rho: ArrayLike, snap: bool = True) -> FloatArray:
        """
        Inverse kinematics of an end-effector given in polar coordinates about the base.

        ``theta2 = +-acos((rho^2 - L1^2 - L2^2) / (2 L1 L2))``,
        ``theta1 = psi - atan2(L2 sin theta2, L1 + L2 cos theta2)``; ``theta1`` is shifted by a
        multiple of 2 pi into the joint-1 limits when such a shift exists (see
        :meth:`representatives` for the others), and angles within
        :data:`LIMIT_TOLERANCE` of a limit are snapped onto it.

        :param psi: polar angle of the end-effector (rad), any shape.
        :param rho: its distance from the base (m), same shape.
        :param snap: False leaves angles within the tolerance outside a limit as they are (the
            GA's hot path: :meth:`within_limits` accepts them anyway).
        :return: joint angles (rad), shape ``(2,) + shape``; NaN where the point is outside
            the annulus ``R3 <= rho <= R1`` (the limits are not applied: see
            :meth:`within_limits`).
        """
        rho = np.asarray(rho, dtype=float)
        l1, l2 = self.link_lengths
        cos2 = (rho * rho - (l1 * l1 + l2 * l2)) / (2.0 * l1 * l2)
        # Points within rounding of the annulus' edges are reachable (stretched or folded arm).
        outside = np.abs(cos2) > 1.0 + 1e-12
        cos2 = np.minimum(np.maximum(cos2, -1.0), 1.0)
        theta2 = np.arccos(cos2)
        sin2 = np.sqrt(1.0 - cos2 * cos2)
        if self.elbow == 'up':
            theta2, sin2 = -theta2, -sin2
        theta1 = psi - np.arctan2(l2 * sin2, l1 + l2 * cos2)
        (lower, upper), limits2 = self.joint_limits
        if -np.pi <= lower and upper <= np.pi:
            # The representative in [-pi, pi] is inside the limits if any is, but for -pi,
            # which is pi too: the hot path's few operations.
            theta1 = theta1 - 2.0 * np.pi * np.round(theta1 / (2.0 * np.pi))
            theta1 = np.where(theta1 < lower - LIMIT_TOLERANCE, theta1 + 2.0 * np.pi * (
                theta1 <= LIMIT_TOLERANCE - np.pi), theta1)
            if snap:
                theta1 = snap_into(theta1, (lower, upper))
        else:
            theta1 = wrap_into(theta1, (lower, upper))
        if snap:
            theta2 = snap_into(theta2, limits2)
        if np.any(outside):
            theta1 = np.where(outside, np.nan, theta1)
            theta2 = np.where(outside, np.nan, theta2)
        return np.stack([theta1, theta2])

    def within_limits(self, q: ArrayLike) -> NDArray[np.bool_]:
        """
        Tell where every joint angle lies within its limits (bounds included).

        :param q: joint angles (rad), shape ``(..., 2)``.
        :return: boolean array of shape ``(...)``; False for NaN.
        """
        return self.within_limits_axis_first(np.moveaxis(np.asarray(q, dtype=float), -1, 0))

    def within_limits_axis_first(self, q: ArrayLike) -> NDArray[np.bool_]:
        """Tell like :meth:`within_limits`, with the joint axis first: ``q`` is ``(2, ...)``."""
        q = np.asarray(q, dtype=float)
        inside = np.ones(q.shape[1:], dtype=bool)
        for angle, (lower, upper) in zip(q, self.joint_limits):
            inside &= (angle >= lower - LIMIT_TOLERANCE) & (angle <= upper + LIMIT_TOLERANCE)
        return inside

    def representatives(self, q: ArrayLike) -> FloatArray:
        """
        List every configuration of the same pose as ``q`` inside the limits, lowest first.

        The pose repeats when ``theta1`` turns by 2 pi: a joint 1 whose range spans more than
        a turn reaches it in two (or more) ways, which differ in how far they are from a given
        target. ``theta2`` is kept as it is (its branch is the elbow's).

        :param q: joint angles (rad), shape ``(2,)``.
        :return: shape ``(r, 2)``; angles within :data:`LIMIT_TOLERANCE` of a limit are snapped
            onto it; ``r = 0`` when no turn of ``q`` fits the limits (or ``q`` is not finite).
        """
        q = np.asarray(q, dtype=float).reshape(2)
        (lower, upper), (lower2, upper2) = self.joint_limits
        if not (np.all(np.isfinite(q))
                and lower2 - LIMIT_TOLERANCE <= q[1] <= upper2 + LIMIT_TOLERANCE):
            return np.zeros((0, 2))
        turn = 2.0 * np.pi
        first = math.ceil((lower - LIMIT_TOLERANCE - q[0]) / turn)
        last = math.floor((upper + LIMIT_TOLERANCE - q[0]) / turn)
        theta1 = snap_into(q[0] + turn * np.arange(first, last + 1), self.joint_limits[0])
        theta2 = snap_into(np.full(len(theta1), q[1]), self.joint_limits[1])
        return np.stack([theta1, theta2], axis=-1).reshape(-1, 2)

    def reachable(self, xy: ArrayLike) -> NDArray[np.bool_]:
        """
        Tell where the inverse kinematics has a solution inside the joint limits.

        :param xy: end-effector positions (m), shape ``(..., 2)``.
        """
        return self.within_limits(self.inverse(xy))

    def workspace_bounds(self, resolution: int = 91) -> FloatArray:
        """
        Bound the end-effector positions reachable within the joint limits by a box.

        The box is sampled on a ``resolution x resolution`` joint grid and padded by one grid
        cell of end-effector motion, so it contains the reachable set. Cached per arm geometry:
        the planner asks for it on every request.

        :return: ``[[x_min, x_max], [y_min, y_max]]`` in metres.
        """
        return _workspace_bounds(tuple(self.link_lengths), tuple(map(tuple, self.joint_limits)),
                                 resolution).copy()


@functools.lru_cache(maxsize=32)
def _workspace_bounds(link_lengths: tuple[float, float],
                      joint_limits: tuple[tuple[float, float], ...],
                      resolution: int) -> FloatArray:
    arm = TwoLinkArm(np.array(link_lengths), np.array(joint_limits))
    grids = [np.linspace(lo, hi, resolution) for lo, hi in joint_limits]
    q = np.stack(np.meshgrid(*grids, indexing='ij'), axis=-1).reshape(-1, 2)
    xy = arm.forward(q)
    cell = max(hi - lo for lo, hi in joint_limits) / (resolution - 1)
    pad = cell * arm.outer_radius
    lower = np.maximum(xy.min(axis=0) - pad, -arm.outer_radius)
    upper = np.minimum(xy.max(axis=0) + pad, arm.outer_radius)
    return np.stack([lower, upper], axis=-1)


def wrap_into(angle: ArrayLike, limits: ArrayLike) -> FloatArray:
    """
    Shift angles by multiples of 2 pi so that they fall inside ``[lower, upper]`` when possible.

    An angle inside the limits is kept, any other is shifted to the lowest turn inside them; an
    angle within :data:`LIMIT_TOLERANCE` of a limit counts as inside and is snapped onto it
    (:func:`snap_into`). Where no shift fits (the limits span less
    than 2 pi and the angle is outside them), the angle is mapped to the shift closest to the
    middle of the limits, so that it stays outside.

    :param angle: angles (rad), any shape.
    :param limits: ``(lower, upper)`` (rad).
    :return: shifted angles (rad), same shape; NaN stays NaN.
    """
    lower, upper = (float(v) for v in limits)
    base = lower - LIMIT_TOLERANCE
    angle = np.asarray(angle, dtype=float)
    shifted = base + np.mod(angle - base, 2.0 * np.pi)
    middle = 0.5 * (lower + upper)
    alternative = shifted - 2.0 * np.pi
    fits = shifted <= upper + LIMIT_TOLERANCE
    closer = np.abs(alternative - middle) < np.abs(shifted - middle)
    inside = (angle >= base) & (angle <= upper + LIMIT_TOLERANCE)
    shifted = np.where(inside, angle, np.where(fits | ~closer, shifted, alternative))
    return snap_into(shifted, (lower, upper))


def snap_into(angle: ArrayLike, limits: ArrayLike) -> FloatArray:
    """
    Move angles within :data:`LIMIT_TOLERANCE` outside ``[lower, upper]`` onto the limit.

    ``-0.0`` becomes ``0.0``; angles farther outside, and NaN, are returned as they are.

    :param angle: angles (rad), any shape.
    :param limits: ``(lower, upper)`` (rad).
    """
    lower, upper = (float(v) for v in limits)
    angle = np.asarray(angle, dtype=float) + 0.0
    clipped = np.minimum(np.maximum(angle, lower), upper)
    return np.where(np.abs(clipped - angle) <= LIMIT_TOLERANCE, clipped, angle)
