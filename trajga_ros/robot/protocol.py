"""
The one small protocol through which the planning layer talks to an arm.

A robot is a serial chain of ``n`` joints (revolute: rad, prismatic: m). The planner needs of it
only: its joint names and limits, the forward kinematics of its tip, inverse kinematics where it
has one, a configuration's clearance from the obstacles (self-collision included) and the
continuous certificate of a straight joint-space segment. Everything else (how the collision
geometry is modelled, what exact test certifies a segment) stays behind the implementation.

Arrays put the joint axis last, ``(..., n)``, and batch dimensions first.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.robot.obstacles import Obstacles

FloatArray = NDArray[np.float64]
BoolArray = NDArray[np.bool_]


@dataclass(frozen=True)
class PoseGoal:
    """
    A goal for the tip link: a position, and an orientation unless ``orientation`` is None.

    :param position: ``(x, y, z)`` in the planning frame (m); a planar arm ignores ``z``.
    :param orientation: unit quaternion ``(qx, qy, qz, qw)``, or None (position only).
    :param tolerance: how far (m) the tip may end from ``position``.
    :param angle_tolerance: how far (rad) its orientation may end from ``orientation``.
    """

    position: FloatArray
    orientation: FloatArray | None = None
    tolerance: float = 1e-4
    angle_tolerance: float = 1e-3


@dataclass(frozen=True)
class InverseResult:
    """
    What inverse kinematics found for a :class:`PoseGoal`.

    :param configurations: joint vectors that reach the goal within its tolerances, inside the
        joint limits, shape ``(m, n)``; ``m = 0`` when none was found.
    :param position_error: the least distance (m) from the goal's position that any attempt
        reached (0 when found): the reason a person reads when ``m = 0``.
    :param angle_error: likewise for the orientation (rad).
    """

    configurations: FloatArray
    position_error: float
    angle_error: float = 0.0


@runtime_checkable
class Robot(Protocol):
    """The arm as the planning layer sees it."""

    @property
    def name(self) -> str:
        """A short name for logs (``'two_link'``, ``'panda'``)."""

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The planned joints, in the order of every joint vector."""

    @property
    def dof(self) -> int:
        """Number ``n`` of planned joints."""

    @property
    def joint_limits(self) -> FloatArray:
        """``[[lower, upper], ...]`` per joint (rad or m), shape ``(n, 2)``."""

    @property
    def max_velocity(self) -> FloatArray:
        """Velocity limit of each joint (rad/s or m/s), shape ``(n,)``."""

    def within_limits(self, q: ArrayLike) -> BoolArray:
        """Tell whether each configuration ``(..., n)`` lies inside the joint limits."""

    def tip_position(self, q: ArrayLike) -> FloatArray:
        """Forward kinematics of the tip link: positions ``(..., 3)`` (m) in the planning frame."""

    def inverse(self, goal: PoseGoal, seeds: ArrayLike | None = None) -> InverseResult:
        """
        Return configurations that put the tip at ``goal`` (several where the arm is redundant).

        :param seeds: configurations ``(s, n)`` to start from (the start of the plan, say).
        :raises NotImplementedError: when the robot has no inverse kinematics.
        """

    def clearance(self, q: ArrayLike, obstacles: Obstacles) -> FloatArray:
        """
        Return a lower bound of each configuration's distance (m) from collision, ``(...)``.

        The least distance between the robot's collision geometry and the obstacles, and
        between pairs of its links that may collide; negative when they overlap.
        """

    def certify(self, q_path: ArrayLike, obstacles: Obstacles, clearance: float) -> BoolArray:
        """
        Certify, continuously, a path read as straight segments in joint space.

        :param q_path: configurations ``(..., steps + 1, n)``.
        :param clearance: distance (m) every configuration on every segment must keep.
        :return: ``(..., steps)``: True where every configuration of the segment keeps the
            clearance (proven); False where that could not be proven (never optimistic).
        """
