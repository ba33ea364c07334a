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
and the angles of every joint but two, ``u < v`` (the redundancy), give the other two in closed
form. With those ``n - 2`` angles, joint ``u`` sits at a known ``P_u``, links ``u .. v - 1``
form a rigid segment ``D_1`` from joint ``u`` to joint ``v`` and links ``v .. n`` a rigid
segment ``D_2`` from joint ``v`` to the tip (both drawn with ``q_u = q_v = 0``); they reach
``w = p - P_u`` as a two-link arm (law of cosines, Craig 2005, sec. 4.4):
``cos e = (|w|^2 - d_1^2 - d_2^2) / (2 d_1 d_2)`` on the branch ``sign(e)``,
``phi_1 = atan2(w) - atan2(d_2 sin e, d_1 + d_2 cos e)``; then ``s_u q_u = phi_1 - angle(D_1)``
and ``s_u q_u + s_v q_v = phi_1 + e - angle(D_2)``. For ``(u, v) = (1, 2)`` this is the elbow of
links 1 and 2. The branch is fixed along a path; choosing the pair chooses which elbow that is.
The joint angles are defined up to turns; :func:`unwrap` picks along a path the representative
nearest the previous sample's, from the start configuration.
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

    def _segments(self, q: FloatArray, pair: tuple[int, int]
                  ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Joint ``u``'s position and the vectors ``D_1``, ``D_2`` (m) of ``q`` (module doc)."""
        u, v = pair
        a = self.absolute(q)
        vectors = self.lengths[:, None] * np.stack([np.cos(a), np.sin(a)], axis=-1)
        return (self.origin + np.sum(vectors[..., :u, :], axis=-2),
                np.sum(vectors[..., u:v, :], axis=-2), np.sum(vectors[..., v:, :], axis=-2))

    def elbow(self, q: FloatArray, pair: tuple[int, int] = (0, 1)) -> FloatArray:
        """
        Angle (rad) from ``D_1`` to ``D_2`` of the pair at configurations ``(..., n)``.

        Wrapped to ``(-pi, pi]``; its sine's sign is the pair's elbow branch. For the pair
        ``(0, 1)`` it is ``a_2 - a_1``, the elbow of links 1 and 2.
        """
        _, first, second = self._segments(q, pair)
        return wrap(np.arctan2(second[..., 1], second[..., 0])
                    - np.arctan2(first[..., 1], first[..., 0]))

    def link_elbow(self, q: FloatArray) -> FloatArray:
        """Angle ``a_2 - a_1`` (rad) of links 1 and 2, wrapped to ``(-pi, pi]``, ``(...)``."""
        a = self.absolute(q)
        return wrap(a[..., 1] - a[..., 0])

    def inverse(self, tip: FloatArray, free: FloatArray, pair: tuple[int, int], branch: float
                ) -> tuple[FloatArray, FloatArray]:
        """
        Joint angles reaching ``tip`` with the other joints at ``free`` (module docstring).

        :param tip: ``(..., 2)`` tip positions (m).
        :param free: ``(..., n - 2)`` angles (rad) of the joints not in ``pair``, in order.
        :param pair: the joints ``u < v`` (0-based) solved in closed form.
        :param branch: the sign, ``+1`` or ``-1``, of the angle from ``D_1`` to ``D_2``.
        :return: joint angles ``(..., n)`` (rad; ``q_u``, ``q_v`` defined up to turns; where
            ``tip`` is out of reach, those of the nearest reachable point on the same ray from
            joint ``u``) and how far (m) each tip is outside the annulus ``(...)`` (0 inside;
            1 + that where ``D_1`` or ``D_2`` vanishes).
        """
        u, v = pair
        tip = np.asarray(tip, dtype=float)
        free = np.asarray(free, dtype=float)
        q = np.zeros(tip.shape[:-1] + (self.n,))
        q[..., [i for i in range(self.n) if i not in pair]] = free
        base, first, second = self._segments(q, pair)
        wrist = tip - base
        distance = np.hypot(wrist[..., 0], wrist[..., 1])
        d1 = np.hypot(first[..., 0], first[..., 1])
        d2 = np.hypot(second[..., 0], second[..., 1])
        out = np.maximum(distance - d1 - d2, 0.0) + np.maximum(np.abs(d1 - d2) - distance, 0.0)
        product = d1 * d2
        out = np.where(product < SHORTEST_LINK ** 2, 1.0 + out, out)
        cosine = np.clip((distance ** 2 - d1 ** 2 - d2 ** 2)
                         / (2 * np.maximum(product, SHORTEST_LINK ** 2)), -1.0, 1.0)
        e = branch * np.arccos(cosine)
        phi1 = np.arctan2(wrist[..., 1], wrist[..., 0]) - np.arctan2(d2 * np.sin(e),
                                                                      d1 + d2 * np.cos(e))
        turn_u = phi1 - np.arctan2(first[..., 1], first[..., 0])
        turn_uv = phi1 + e - np.arctan2(second[..., 1], second[..., 0])
        q[..., u] = self.signs[u] * turn_u
        q[..., v] = self.signs[v] * (turn_uv - turn_u)
        return q, out

    def inverse_absolute(self, tip: FloatArray, absolute: FloatArray, branch: float
                         ) -> tuple[FloatArray, FloatArray]:
        """
        Joint angles reaching ``tip`` with links 3 .. n at absolute angles (module docstring).

        The pair is ``(1, 2)``; the redundancy is the absolute angles ``a_3 .. a_n`` (rad)
        instead of the joints' (the last link's orientation for three links): the wrist
        ``w = p - sum_(i >= 3) L_i (cos a_i, sin a_i)`` is reached by links 1 and 2.

        :param tip: ``(..., 2)`` tip positions (m).
        :param absolute: ``(..., n - 2)`` absolute angles ``a_3 .. a_n`` (rad).
        :param branch: the sign of :meth:`link_elbow`, ``+1`` or ``-1``.
        :return: as :meth:`inverse`.
        """
        absolute = np.asarray(absolute, dtype=float)
        wrist = np.asarray(tip, dtype=float)
        if self.n > 2:
            lengths = self.lengths[2:]
            wrist = wrist - np.stack([np.cos(absolute) @ lengths,
                                      np.sin(absolute) @ lengths], -1)
        q = np.zeros(wrist.shape[:-1] + (self.n,))
        q[..., :2], out = self.inverse(wrist, q[..., 2:2], (0, 1), branch) if self.n == 2 \
            else self._first_two(wrist, branch)
        angles = np.concatenate([self.absolute(q)[..., :2], absolute], axis=-1)
        return self.joints(angles), out

    def _first_two(self, wrist: FloatArray, branch: float) -> tuple[FloatArray, FloatArray]:
        """Joints 1 and 2 ``(..., 2)`` (rad) of links 1 and 2 alone reaching ``wrist`` (m)."""
        two = PlanarChain(self.origin, self.lengths[:2], self.offsets[:2], self.signs[:2])
        return two.inverse(wrist, np.zeros(wrist.shape[:-1] + (0,)), (0, 1), branch)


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
