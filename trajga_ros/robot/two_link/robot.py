"""
The paper's planar two-link arm as a :class:`~trajga_ros.robot.Robot` (Tian & Collins 2004).

A thin adapter over :class:`~trajga_ros.robot.two_link.kinematics.TwoLinkArm` and the exact
geometry of :mod:`~trajga_ros.robot.two_link.collision`: the arm moves in the planning frame's
XY plane (its tip at ``(x, y, 0)``), its collision geometry is its two link segments, and it
collides with point obstacles only (``Obstacles.points``, whose ``z`` is ignored: a point is a
vertical line through the plane). It has no self-collision (two links meet at the elbow only).
The continuous certificate is the exact segment test
:func:`~trajga_ros.robot.two_link.collision.interval_safety_axis_first`, compiled when the
kernels run (:mod:`trajga_ros.robot.two_link.certify`).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.robot.protocol import InverseResult, PoseGoal
from trajga_ros.robot.two_link import certify
from trajga_ros.robot.two_link.collision import link_distances, Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]

#: The kinds of :class:`~trajga_ros.robot.Obstacles` besides points, refused by this arm.
_OTHER_KINDS = ('sphere_centers', 'box_centers', 'cylinder_centers')
#: How many times :meth:`TwoLinkRobot.certify` may halve a segment it cannot certify whole.
CERTIFY_SUBDIVISIONS = 4


class TwoLinkRobot:
    """
    The planar two-link arm behind the robot seam.

    :param arm: its link lengths (m), joint limits (rad) and elbow branch (default: the paper's
        arm, ``L1 = L2 = 1 m``, both joints in ``[0, pi]``).
    :param joint_names: the names of joint 1 and joint 2 (as in joint_states).
    :param max_velocity: the velocity limit (rad/s) of each joint, one value or two.
    :param name: a short name for logs.
    """

    def __init__(self, arm: TwoLinkArm | None = None,
                 joint_names: tuple[str, str] = ('joint1', 'joint2'),
                 max_velocity: ArrayLike = 1.0, name: str = 'two_link') -> None:
        self.arm = arm if arm is not None else TwoLinkArm()
        if len(joint_names) != 2 or len(set(joint_names)) != 2:
            raise ValueError(f'a two-link arm has two distinct joint names, got {joint_names}')
        velocity = np.broadcast_to(np.asarray(max_velocity, dtype=float), (2,)).copy()
        if not np.all(np.isfinite(velocity) & (velocity > 0)):
            raise ValueError(f'max_velocity must be positive (rad/s), got {max_velocity}')
        self._joint_names = tuple(str(joint) for joint in joint_names)
        self._max_velocity = velocity
        self._name = name

    @property
    def name(self) -> str:
        """A short name for logs."""
        return self._name

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint 1 (the base, angle of link 1 from +X) and joint 2 (the elbow)."""
        return self._joint_names

    @property
    def dof(self) -> int:
        """Number of joints: 2."""
        return 2

    @property
    def joint_limits(self) -> FloatArray:
        """``[[lower, upper], ...]`` per joint (rad), shape ``(2, 2)``."""
        return self.arm.joint_limits.copy()

    @property
    def max_velocity(self) -> FloatArray:
        """Velocity limit of each joint (rad/s), shape ``(2,)``."""
        return self._max_velocity.copy()

    def within_limits(self, q: ArrayLike) -> BoolArray:
        """Tell whether each configuration ``(..., 2)`` (rad) is inside the limits (tolerant)."""
        return np.asarray(self.arm.within_limits(q), dtype=bool)

    def tip_position(self, q: ArrayLike) -> FloatArray:
        """
        Forward kinematics of the tip: ``(x, y, 0)`` (m), shape ``(..., 3)``.

        ``x = L1 cos t1 + L2 cos(t1 + t2)``, likewise ``y`` (the paper's eq. 1).
        """
        xy = self.arm.forward(q)
        return np.concatenate([xy, np.zeros(xy.shape[:-1] + (1,))], axis=-1)

    def inverse(self, goal: PoseGoal, seeds: ArrayLike | None = None) -> InverseResult:
        """
        Every configuration that puts the tip at ``goal.position`` within the joint limits.

        The analytic inverse (:meth:`TwoLinkArm.inverse`, the configured elbow branch:
        ``theta2 = +-acos((r^2 - L1^2 - L2^2) / (2 L1 L2))``), then every turn
        ``theta1 + 2 pi n`` of it inside the limits (:meth:`TwoLinkArm.representatives`),
        lowest first. ``z`` and the orientation are ignored (a planar arm's tip has no
        orientation of its own to set).

        :param seeds: unused: the solutions are exact.
        :return: ``(m, 2)`` configurations (rad); ``m = 0`` when the position is out of reach
            (``position_error``: how far (m) outside the annulus ``|L1 - L2| <= r <= L1 + L2``
            it lies) or the limits exclude every solution of this branch (``position_error``
            0: the position itself is reachable).
        """
        target = np.asarray(goal.position, dtype=float).reshape(-1)[:2]
        found = self.arm.representatives(self.arm.inverse(target))
        if len(found):
            return InverseResult(found, 0.0)
        radius = float(np.hypot(*target))
        outside = max(radius - self.arm.outer_radius, self.arm.inner_radius - radius, 0.0)
        return InverseResult(found, outside)

    def clearance(self, q: ArrayLike, obstacles: Obstacles) -> FloatArray:
        """
        Least distance (m) from the two link segments to the point obstacles, shape ``(...)``.

        Exact (:func:`~trajga_ros.robot.two_link.collision.link_distances`); ``inf`` without
        obstacles.

        :raises ValueError: when ``obstacles`` holds spheres, boxes or cylinders (this arm is
            checked against points only).
        """
        points = self._points(obstacles)
        q = np.asarray(q, dtype=float)
        if len(points) == 0:
            return np.full(q.shape[:-1], np.inf)
        return link_distances(q, self.arm.link_lengths, points).min(axis=(-2, -1))

    def certify(self, q_path: ArrayLike, obstacles: Obstacles, clearance: float) -> BoolArray:
        """
        Certify each straight joint-space segment of ``q_path`` (exact, continuous).

        :param q_path: configurations (rad), shape ``(..., steps + 1, 2)``.
        :param clearance: distance (m) the links keep from every point on every segment.
        :return: ``(..., steps)``: True where proven collision-free (the paper's segment test
            with the clearance, :mod:`trajga_ros.robot.two_link.certify`, halving an
            uncertain segment up to :data:`CERTIFY_SUBDIVISIONS` times).
        :raises ValueError: on obstacle kinds other than points, or a path of another shape.
        """
        q_path = np.asarray(q_path, dtype=float)
        if q_path.ndim < 2 or q_path.shape[-1] != 2:
            raise ValueError(f'q_path must have shape (..., steps + 1, 2), got {q_path.shape}')
        scene = Scene(self._points(obstacles), clearance)
        return certify.interval_safety_axis_first(np.moveaxis(q_path, -1, 0),
                                                  self.arm.link_lengths, scene,
                                                  subdivisions=CERTIFY_SUBDIVISIONS)

    @staticmethod
    def _points(obstacles: Obstacles) -> FloatArray:
        """Return the obstacles' points in the plane ``(p, 2)`` (m); refuse any other kind."""
        others = [kind for kind in _OTHER_KINDS if len(getattr(obstacles, kind))]
        if others:
            raise ValueError(f'the planar two-link arm is checked against point obstacles only, '
                             f'got {", ".join(others)}')
        return np.asarray(obstacles.points, dtype=float).reshape(-1, 3)[:, :2]
