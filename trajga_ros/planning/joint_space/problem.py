"""
A planning request for a serial chain in joint space: robot, scene, ends and path-model sizes.

Everything is checked on construction; a bad field raises ValueError naming it. Whether the
ends are inside the limits, reachable and free is the planner's verdict (an outcome), not an
input error.
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import NDArray
from trajga_ros.robot import Obstacles, PoseGoal, Robot
from trajga_ros.robot.chain.robot import ChainRobot

FloatArray = NDArray[np.float64]

#: Default acceleration limit: the velocity limit reached in this time (s).
ACCELERATION_TIME = 0.5


def _vector(value: object, name: str, n: int, *, positive: bool = False,
            non_negative: bool = False) -> FloatArray:
    """Check a finite ``(n,)`` vector (one number for all joints); ValueError names it."""
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f'{name} must be numbers, got {value!r}') from None
    if array.ndim == 0 or array.size == 1:
        array = np.full(n, float(array.reshape(-1)[0]))
    if array.shape != (n,):
        raise ValueError(f'{name} must have one value per joint ({n}), got shape {array.shape}')
    if not np.all(np.isfinite(array)):
        raise ValueError(f'{name} must be finite, got {array.tolist()}')
    if positive and not np.all(array > 0):
        raise ValueError(f'{name} must be > 0, got {array.tolist()}')
    if non_negative and not np.all(array >= 0):
        raise ValueError(f'{name} must be >= 0, got {array.tolist()}')
    return array


def _count(value: object, name: str, low: int, high: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low \
            or (high is not None and value > high):
        bound = f'in {low}..{high}' if high is not None else f'>= {low}'
        raise ValueError(f'{name} must be an integer {bound}, got {value!r}')
    return int(value)


@dataclass(frozen=True)
class JointSpaceProblem:
    """
    What to plan: from joint vector ``start`` to ``goal`` among ``obstacles``.

    :param robot: the arm (:class:`trajga_ros.robot.Robot`).
    :param obstacles: the scene, in the planning frame.
    :param start: ``(n,)`` joint positions (rad or m).
    :param goal: ``(n,)`` joint positions, or a :class:`PoseGoal` of the tip (inverse
        kinematics gives the configurations to choose among).
    :param clearance: distance (m) kept from every obstacle and between links.
    :param weights: ``w_i >= 0`` of ``T = sum_i w_i sum |dq_i|`` (default all 1; not all 0).
    :param interior_points: ``k``, interior knots of the Hermite path (1..16).
    :param steps: ``m`` straight segments the GA scores each path by (>= k + 1).
    :param dense_factor: the reported path samples the same curve at ``m * dense_factor``.
    :param max_velocity: per-joint limit (rad/s or m/s) of the trajectory; default the robot's.
    :param max_acceleration: per-joint limit (rad/s^2 or m/s^2); default the velocity limit
        reached in :data:`ACCELERATION_TIME`.
    :param execution_margin: extra distance (m) the reported path keeps beyond ``clearance``
        (the controller's interpolation between its points); at most half the ends' spare.
    """

    robot: Robot
    obstacles: Obstacles
    start: FloatArray
    goal: FloatArray | PoseGoal
    clearance: float = 0.0
    weights: FloatArray | None = None
    interior_points: int = 3
    steps: int = 32
    dense_factor: int = 4
    max_velocity: FloatArray | None = None
    max_acceleration: FloatArray | None = None
    execution_margin: float = 1e-3

    def __post_init__(self) -> None:
        robot = self.robot
        if not isinstance(robot, Robot):
            raise ValueError(f'robot must implement trajga_ros.robot.Robot, got {robot!r}')
        if not isinstance(self.obstacles, Obstacles):
            raise ValueError(f'obstacles must be trajga_ros.robot.Obstacles, got '
                             f'{type(self.obstacles).__name__}')
        n = robot.dof
        set_ = object.__setattr__
        set_(self, 'start', _vector(self.start, 'start', n))
        if not isinstance(self.goal, PoseGoal):
            set_(self, 'goal', _vector(self.goal, 'goal', n))
        for name in ('clearance', 'execution_margin'):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float, np.floating)) \
                    or not math.isfinite(value) or value < 0:
                raise ValueError(f'{name} must be a finite number >= 0 (m), got {value!r}')
            set_(self, name, float(value))
        weights = np.ones(n) if self.weights is None else _vector(
            self.weights, 'weights', n, non_negative=True)
        if not np.any(weights > 0):
            raise ValueError('weights must not all be 0')
        set_(self, 'weights', weights)
        k = _count(self.interior_points, 'interior_points', 1, 16)
        set_(self, 'interior_points', k)
        set_(self, 'steps', _count(self.steps, 'steps', k + 1))
        set_(self, 'dense_factor', _count(self.dense_factor, 'dense_factor', 1, 64))
        velocity = robot.max_velocity if self.max_velocity is None else self.max_velocity
        set_(self, 'max_velocity', _vector(velocity, 'max_velocity', n, positive=True))
        acceleration = self.max_velocity / ACCELERATION_TIME if self.max_acceleration is None \
            else self.max_acceleration
        set_(self, 'max_acceleration', _vector(acceleration, 'max_acceleration', n,
                                               positive=True))

    @property
    def dof(self) -> int:
        """Number of planned joints."""
        return self.robot.dof

    def cost(self, q_path: FloatArray) -> FloatArray:
        """Compute ``T = sum_i w_i sum_j |q_(j+1),i - q_j,i|`` (rad) of paths ``(..., N, n)``."""
        return np.sum(np.abs(np.diff(q_path, axis=-2)), axis=-2) @ self.weights


def certify_spans(robot: Robot, q_path: FloatArray, obstacles: Obstacles,
                  clearance: float) -> NDArray[np.bool_]:
    """
    ``robot.certify``, allowed to stop at the first refused segment from each end of a path.

    For callers that need only whether a path is whole, how far from its ends it is certified,
    or the fraction certified from the ends (the segments between the first refusals from the
    start and from the goal are then False: not certified). A
    :class:`~trajga_ros.robot.chain.robot.ChainRobot` stops there (``span=True``); other
    robots certify every segment (also a valid answer). ``(..., steps + 1, n)`` to
    ``(..., steps)`` bool.
    """
    if isinstance(robot, ChainRobot):
        return robot.certify(q_path, obstacles, clearance, span=True)
    return robot.certify(q_path, obstacles, clearance)
