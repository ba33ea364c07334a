"""
A planar chain of revolute joints about z, read through the robot seam, and its inverse kinematics.

:meth:`PlanarChain.of` reads a robot's joint frames and tip at ``q = 0``
(:meth:`ChainRobot.joint_frames`, :meth:`~ChainRobot.tip_position`): link ``i`` runs from joint
``i``'s origin to joint ``i + 1``'s (the last one to the tip), with length ``L_i`` (m) and
angle ``alpha_i`` (rad) from +x at ``q = 0``, and each joint turns about ``s_i z``,
``s_i = +-1``. The absolute angle of link ``i`` from +x is then

    a_i = alpha_i + sum_(j <= i) s_j q_j,

and the tip is ``o_1 + sum_i L_i (cos a_i, sin a_i)``. The model is held to the robot's own
forward kinematics at random configurations on construction; a robot it does not describe (a
prismatic joint, an axis off z, links off one plane) is refused with a ValueError.

The inverse kinematics (:meth:`PlanarChain.inverse`) is the task-space form's: the tip position
and the absolute angles ``a_3 .. a_n`` of the last ``n - 2`` links (the redundancy) give the
wrist ``w = p - sum_(i >= 3) L_i (cos a_i, sin a_i)``; links 1 and 2 reach it in closed form
(law of cosines, Craig 2005, sec. 4.4): ``cos e = (|w|^2 - L_1^2 - L_2^2) / (2 L_1 L_2)`` on
the elbow branch ``sign(e)``, ``a_1 = atan2(w) - atan2(L_2 sin e, L_1 + L_2 cos e)``,
``a_2 = a_1 + e``. The joint angles are defined up to turns; :func:`unwrap` picks along a path
the representative nearest the previous sample's, from the start configuration.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from trajga_ros.robot import Robot

FloatArray = NDArray[np.float64]

#: Largest disagreement (m) of the model with the robot's forward kinematics.
MODEL_TOLERANCE = 1e-7
#: Shortest first or second link (m) the closed-form inverse kinematics takes.
SHORTEST_LINK = 1e-6


@dataclass(frozen=True)
class PlanarChain:
    """
    A planar revolute chain (module docstring).

    :param origin: ``(2,)`` position (m) of joint 1 in the plane.
    :param lengths: ``(n,)`` link lengths ``L_i`` (m).
    :param offsets: ``(n,)`` link angles ``alpha_i`` (rad) at ``q = 0``.
    :param signs: ``(n,)`` ``s_i = +-1``, joint ``i`` turns about ``s_i z``.
    """

    origin: FloatArray
    lengths: FloatArray
    offsets: FloatArray
    signs: FloatArray

    @classmethod
    def of(cls, robot: Robot, checks: int = 8, seed: int = 0) -> PlanarChain:
        """
        Read the planar chain of ``robot`` (module docstring).

        :param checks: random configurations (within finite limits) the model is held to.
        :raises ValueError: when the robot is not a planar chain of revolute joints about z.
        """
        n = robot.dof
        if n < 2:
            raise ValueError(f'the task-space form needs at least 2 joints, got {n}')
        axes, origins = (np.asarray(a, dtype=float) for a in robot.joint_frames(np.zeros(n)))
        tip = np.asarray(robot.tip_position(np.zeros(n)), dtype=float)
        if not np.allclose(np.abs(axes[:, 2]), 1.0, atol=1e-9):
            raise ValueError('the task-space form plans planar chains: every joint axis must '
                             f'be z, got axes {np.round(axes, 6).tolist()}')
        points = np.vstack([origins, tip[None, :]])
        if np.ptp(points[:, 2]) > MODEL_TOLERANCE:
            raise ValueError('the task-space form plans planar chains: the joints and the tip '
                             'must lie in one plane z = const')
        links = np.diff(points[:, :2], axis=0)
        lengths = np.linalg.norm(links, axis=1)
        if np.any(lengths[:2] < SHORTEST_LINK):
            raise ValueError(f'the first two links must have a length, got {lengths[:2]} m')
        chain = cls(points[0, :2].copy(), lengths, np.arctan2(links[:, 1], links[:, 0]),
                    np.sign(axes[:, 2]))
        limits = np.asarray(robot.joint_limits, dtype=float)
        low = np.where(np.isfinite(limits[:, 0]), limits[:, 0], -np.pi)
        high = np.where(np.isfinite(limits[:, 1]), limits[:, 1], np.pi)
        q = np.random.default_rng(seed).uniform(low, high, (checks, n))
        reached = np.asarray(robot.tip_position(q), dtype=float)[:, :2]
        if np.max(np.abs(reached - chain.tip(q))) > MODEL_TOLERANCE:
            raise ValueError('the task-space form plans planar chains of revolute joints: '
                             "this robot's forward kinematics is not one")
        return chain

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.lengths)

    @property
    def reach(self) -> float:
        """Longest distance (m) of the tip from joint 1, ``sum L_i``."""
        return float(np.sum(self.lengths))

    def absolute(self, q: FloatArray) -> FloatArray:
        """Absolute link angles ``a_i`` (rad) of configurations ``(..., n)``, same shape."""
        return self.offsets + np.cumsum(self.signs * np.asarray(q, dtype=float), axis=-1)

    def joints(self, absolute: FloatArray) -> FloatArray:
        """Joint angles (rad) of absolute link angles ``(..., n)`` (:meth:`absolute` inverted)."""
        relative = np.diff(np.asarray(absolute, dtype=float) - self.offsets, axis=-1,
                           prepend=0.0)
        return self.signs * relative

    def tip(self, q: FloatArray) -> FloatArray:
        """Tip positions ``(..., 2)`` (m) of configurations ``(..., n)``."""
        a = self.absolute(q)
        return self.origin + np.stack([np.cos(a) @ self.lengths, np.sin(a) @ self.lengths], -1)

    def elbow(self, q: FloatArray) -> FloatArray:
        """Elbow angle ``e = a_2 - a_1`` (rad) wrapped to ``(-pi, pi]``, ``(...)``."""
        a = self.absolute(q)
        return wrap(a[..., 1] - a[..., 0])

    def inverse(self, tip: FloatArray, redundant: FloatArray, branch: float
                ) -> tuple[FloatArray, FloatArray]:
        """
        Joint angles reaching ``tip`` with the last links at ``redundant`` (module docstring).

        :param tip: ``(..., 2)`` tip positions (m).
        :param redundant: ``(..., n - 2)`` absolute angles ``a_3 .. a_n`` (rad).
        :param branch: the elbow's sign, ``+1`` or ``-1``.
        :return: joint angles ``(..., n)`` (rad, defined up to turns; where the wrist is out
            of reach, those of the nearest reachable wrist on the same ray) and how far (m)
            each wrist is outside links 1 and 2's annulus ``(...)`` (0 inside).
        """
        redundant = np.asarray(redundant, dtype=float)
        wrist = np.asarray(tip, dtype=float) - self.origin
        if self.n > 2:
            lengths = self.lengths[2:]
            wrist = wrist - np.stack([np.cos(redundant) @ lengths,
                                      np.sin(redundant) @ lengths], -1)
        l1, l2 = self.lengths[:2]
        distance = np.hypot(wrist[..., 0], wrist[..., 1])
        outer, inner = l1 + l2, abs(l1 - l2)
        out = np.maximum(distance - outer, 0.0) + np.maximum(inner - distance, 0.0)
        cosine = np.clip((distance ** 2 - l1 ** 2 - l2 ** 2) / (2 * l1 * l2), -1.0, 1.0)
        e = branch * np.arccos(cosine)
        a1 = np.arctan2(wrist[..., 1], wrist[..., 0]) - np.arctan2(l2 * np.sin(e),
                                                                    l1 + l2 * np.cos(e))
        absolute = np.concatenate([a1[..., None], (a1 + e)[..., None], redundant], axis=-1)
        return self.joints(absolute), out


def wrap(angle: FloatArray) -> FloatArray:
    """Wrap angles (rad) to ``(-pi, pi]``."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2 * np.pi)


def unwrap(raw: FloatArray, start: FloatArray) -> FloatArray:
    """
    Make joint paths continuous: each sample the representative nearest the previous one.

    :param raw: ``(..., N, n)`` joint angles (rad) defined up to turns; sample 0 equals
        ``start`` up to turns (and rounding).
    :param start: ``(n,)`` the first sample, taken as it is (rad).
    :return: ``(..., N, n)`` with sample 0 ``start`` and no step over pi (rad).
    """
    raw = np.asarray(raw, dtype=float)
    steps = wrap(np.diff(raw, axis=-2))
    first = np.broadcast_to(np.asarray(start, dtype=float), raw[..., :1, :].shape)
    return np.concatenate([first, first + np.cumsum(steps, axis=-2)], axis=-2)
