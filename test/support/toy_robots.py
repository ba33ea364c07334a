"""
A test double of the robot seam: a planar arm of ``n`` revolute links, honest and fast.

The arm lies in the plane ``z = 0``, its base at the origin, every joint about ``+z`` (the
angle of link ``j`` from ``+x`` is ``q_0 + ... + q_j``). Each link is a capsule: the segment
between its joints, of radius ``link_radius`` (m). Obstacles are the points and spheres of
:class:`~trajga_ros.robot.obstacles.Obstacles` (exact capsule-sphere distances in 3-D); boxes
and cylinders are refused (NotImplementedError): this is a double, not a robot model. Links
that are not adjacent may collide with each other (exact segment-segment distances in the
plane).

The certificate of a joint-space segment is the classical motion bound: over ``q_a -> q_b``
every point of link ``j`` moves by at most ``M_j = sum_{i <= j} R_ij |dq_i|`` (arc length),
``R_ij`` the length of links ``i..j``, so a distance that is ``d_a`` and ``d_b`` at the ends
stays at least ``(d_a + d_b - M) / 2`` in between (the two cones ``d_a - s M``,
``d_b - (1 - s) M`` meet there); where that is below the clearance the segment is halved, up to
:data:`MAX_DEPTH` times, and refused (False) when it still is.

It also offers the two methods the chain IK uses (:meth:`PlanarArm.joint_frames`,
:meth:`PlanarArm.tip_pose`) and :meth:`PlanarArm.colliding_pairs`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike
from trajga_ros.robot import InverseResult, Obstacles, PoseGoal

#: Halvings of a segment before the certificate gives up on it.
MAX_DEPTH = 14


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """
    Distance (m) from points ``p`` to segments ``a b``, broadcast over leading axes, ``(..., d)``.

    The closest point is ``a + t (b - a)`` with ``t`` the clipped projection.
    """
    ab = b - a
    length2 = np.maximum(np.sum(ab * ab, axis=-1), 1e-300)
    t = np.clip(np.sum((p - a) * ab, axis=-1) / length2, 0.0, 1.0)
    return np.linalg.norm(p - (a + t[..., None] * ab), axis=-1)


def segment_segment_distance_2d(a: np.ndarray, b: np.ndarray, c: np.ndarray,
                                d: np.ndarray) -> np.ndarray:
    """Distance (m) between planar segments ``a b`` and ``c d`` (0 when they cross)."""
    def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]

    d1, d2 = cross(b - a, c - a), cross(b - a, d - a)
    d3, d4 = cross(d - c, a - c), cross(d - c, b - c)
    crossing = (d1 * d2 < 0) & (d3 * d4 < 0)
    ends = np.minimum(np.minimum(point_segment_distance(a, c, d), point_segment_distance(b, c, d)),
                      np.minimum(point_segment_distance(c, a, b), point_segment_distance(d, a, b)))
    return np.where(crossing, 0.0, ends)


class PlanarArm:
    """
    A planar arm of capsule links implementing :class:`trajga_ros.robot.Robot`.

    :param link_lengths: ``(n,)`` (m).
    :param link_radius: capsule radius of every link (m).
    :param limits: ``(n, 2)`` joint limits (rad); default ``[-pi, pi]`` each.
    :param velocity: velocity limit of every joint (rad/s).
    """

    def __init__(self, link_lengths: ArrayLike, link_radius: float = 0.02,
                 limits: ArrayLike | None = None, velocity: float = 2.0) -> None:
        self.lengths = np.asarray(link_lengths, dtype=float)
        n = len(self.lengths)
        self.link_radius = float(link_radius)
        self._limits = (np.tile([-np.pi, np.pi], (n, 1)) if limits is None
                        else np.asarray(limits, dtype=float).reshape(n, 2))
        self._velocity = np.full(n, float(velocity))
        # R_ij: length of links i..j (j >= i), 0 below the diagonal: the lever of joint i on j.
        reach = np.cumsum(self.lengths)
        self._levers = np.triu(reach[None, :] - np.concatenate([[0.0], reach[:-1]])[:, None])
        self.self_pairs = [(i, j) for i in range(n) for j in range(i + 2, n)]
        self.evaluated = 0

    name = 'planar_toy'

    @property
    def joint_names(self) -> tuple[str, ...]:
        """``joint1 .. jointn``."""
        return tuple(f'joint{i + 1}' for i in range(self.dof))

    @property
    def dof(self) -> int:
        """Number of joints."""
        return len(self.lengths)

    @property
    def joint_limits(self) -> np.ndarray:
        """``(n, 2)`` (rad)."""
        return self._limits.copy()

    @property
    def max_velocity(self) -> np.ndarray:
        """``(n,)`` (rad/s)."""
        return self._velocity.copy()

    def within_limits(self, q: ArrayLike) -> np.ndarray:
        """Whether each ``(..., n)`` lies inside the limits."""
        q = np.asarray(q, dtype=float)
        return np.all((q >= self._limits[:, 0]) & (q <= self._limits[:, 1]), axis=-1)

    def joint_positions(self, q: ArrayLike) -> np.ndarray:
        """Positions (m) of the base, every joint and the tip, ``(..., n + 1, 3)``."""
        q = np.asarray(q, dtype=float)
        angle = np.cumsum(q, axis=-1)
        steps = self.lengths[:, None] * np.stack([np.cos(angle), np.sin(angle)], axis=-1)
        xy = np.cumsum(steps, axis=-2)
        xy = np.concatenate([np.zeros(q.shape[:-1] + (1, 2)), xy], axis=-2)
        return np.concatenate([xy, np.zeros(xy.shape[:-1] + (1,))], axis=-1)

    def tip_position(self, q: ArrayLike) -> np.ndarray:
        """Tip positions (m), ``(..., 3)``."""
        return self.joint_positions(q)[..., -1, :]

    def joint_frames(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """World axes ``(..., n, 3)`` and origins ``(..., n, 3)`` (m) of the joints."""
        origins = self.joint_positions(q)[..., :-1, :]
        axes = np.zeros_like(origins)
        axes[..., 2] = 1.0
        return axes, origins

    def tip_pose(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Tip position ``(..., 3)`` (m) and orientation quaternion ``(..., 4)`` (x, y, z, w)."""
        q = np.asarray(q, dtype=float)
        half = 0.5 * np.sum(q, axis=-1)
        zero = np.zeros_like(half)
        return self.tip_position(q), np.stack([zero, zero, np.sin(half), np.cos(half)], -1)

    def inverse(self, goal: PoseGoal, seeds: ArrayLike | None = None) -> InverseResult:
        """Numerical IK of :mod:`trajga_ros.robot.chain.inverse` (seeded, deterministic)."""
        from trajga_ros.robot.chain import inverse
        return inverse.solve(self, goal, seeds=seeds, rng=np.random.default_rng(0))

    def _spheres(self, obstacles: Obstacles) -> tuple[np.ndarray, np.ndarray]:
        if len(obstacles.box_centers) or len(obstacles.cylinder_centers):
            raise NotImplementedError('the planar toy arm checks points and spheres only')
        centres = np.concatenate([obstacles.points, obstacles.sphere_centers])
        radii = np.concatenate([np.zeros(len(obstacles.points)), obstacles.sphere_radii])
        return centres, radii

    def pair_distances(self, q: ArrayLike, obstacles: Obstacles) -> np.ndarray:
        """
        Distances (m) of every checked pair, ``(..., n + s)``, negative on overlap.

        Link ``j`` to its nearest obstacle (``n`` columns), then each non-adjacent link pair.
        """
        self.evaluated += int(np.prod(np.shape(q)[:-1]))
        joints = self.joint_positions(q)
        a, b = joints[..., :-1, :], joints[..., 1:, :]
        centres, radii = self._spheres(obstacles)
        if len(centres):
            dist = point_segment_distance(centres[:, None, :], a[..., None, :, :],
                                          b[..., None, :, :])
            links = np.min(dist - radii[:, None], axis=-2) - self.link_radius
        else:
            links = np.full(a.shape[:-1], np.inf)
        if not self.self_pairs:
            return links
        i, j = np.array(self.self_pairs).T
        selfd = segment_segment_distance_2d(a[..., i, :2], b[..., i, :2], a[..., j, :2],
                                            b[..., j, :2]) - 2.0 * self.link_radius
        return np.concatenate([links, selfd], axis=-1)

    def motion_bounds(self, dq: ArrayLike) -> np.ndarray:
        """Bound the motion (m) of each pair's geometry over a segment ``dq``, ``(..., P)``."""
        per_link = np.abs(np.asarray(dq, dtype=float)) @ self._levers
        if not self.self_pairs:
            return per_link
        i, j = np.array(self.self_pairs).T
        return np.concatenate([per_link, per_link[..., i] + per_link[..., j]], axis=-1)

    def clearance(self, q: ArrayLike, obstacles: Obstacles) -> np.ndarray:
        """Least distance (m) from collision of each configuration ``(..., n)``."""
        return np.min(self.pair_distances(q, obstacles), axis=-1)

    def colliding_pairs(self, q: ArrayLike, obstacles: Obstacles,
                        clearance: float = 0.0) -> list[str]:
        """Names of the pairs closer than ``clearance`` at one configuration ``(n,)``."""
        d = self.pair_distances(np.asarray(q, dtype=float)[None, :], obstacles)[0]
        names = [f'link{j + 1} - obstacle' for j in range(self.dof)] + [
            f'link{i + 1} - link{j + 1}' for i, j in self.self_pairs]
        return [name for name, value in zip(names, d) if value < clearance]

    def certify(self, q_path: ArrayLike, obstacles: Obstacles, clearance: float) -> np.ndarray:
        """Certificate of every straight segment of ``(..., steps + 1, n)``, ``(..., steps)``."""
        q_path = np.asarray(q_path, dtype=float)
        shape = q_path.shape[:-2] + (q_path.shape[-2] - 1,)
        q = q_path.reshape(-1, q_path.shape[-2], self.dof)
        d = self.pair_distances(q, obstacles)
        qa, qb = q[:, :-1].reshape(-1, self.dof), q[:, 1:].reshape(-1, self.dof)
        da, db = d[:, :-1].reshape(qa.shape[0], -1), d[:, 1:].reshape(qa.shape[0], -1)
        owner = np.arange(len(qa))
        ok = np.ones(len(qa), dtype=bool)
        for depth in range(MAX_DEPTH + 1):
            bound = 0.5 * (da + db - self.motion_bounds(qb - qa))
            done = np.all(bound >= clearance, axis=-1)
            hopeless = np.any(np.minimum(da, db) < clearance, axis=-1)
            if depth == MAX_DEPTH:
                hopeless |= ~done
            ok[owner[hopeless]] = False
            split = ~done & ~hopeless & ok[owner]
            if not split.any():
                break
            qa, qb, da, db, owner = qa[split], qb[split], da[split], db[split], owner[split]
            qm = 0.5 * (qa + qb)
            dm = self.pair_distances(qm, obstacles)
            qa, qb = np.concatenate([qa, qm]), np.concatenate([qm, qb])
            da, db = np.concatenate([da, dm]), np.concatenate([dm, db])
            owner = np.concatenate([owner, owner])
        return ok.reshape(shape)
