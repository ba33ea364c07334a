"""
The one collision model, cost and verdict every planner of the benchmark is held to.

Collision: both links against every point obstacle with the scenario's clearance, checked
continuously by :func:`~trajga_ros.robot.two_link.collision.interval_safety_axis_first`, the
certificate trajga's own planner uses. A joint-space segment is certified piece by piece, each
piece moving no joint by more than :data:`MAX_PIECE` (the certificate's slack grows with the square
of the motion, so short pieces waste almost no free space). Joint limits:
:class:`trajga_ros.robot.two_link.kinematics.TwoLinkArm`.
Cost: ``T`` of :func:`trajga_ros.core.objective.joint_motion_cost_axis_first`, weights
``(mu, 1 - mu)``,
on each planner's final joint path. Verdict: a path claimed valid is re-checked by the test
suite's independent dense checker (``benchmarks/independent_check.py``), which shares no code with
the certificate; a claimed path that fails it is a *false success*.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.core.objective import joint_motion_cost_axis_first, joint_weights
from trajga_ros.planning import check_endpoint, PlanningProblem
from trajga_ros.robot.two_link.collision import interval_safety_axis_first

from benchmarks import independent_check

FloatArray = NDArray[np.float64]

#: Largest joint change (rad) of one certified piece of a straight joint-space segment.
MAX_PIECE = math.radians(1.0)
#: Angles (rad) and positions within this of each other count as equal in the verdict.
ENDPOINT_TOLERANCE = 1e-6


@dataclass(frozen=True)
class Task:
    """
    One scenario of the benchmark, with everything the planners need to start.

    :param name: the scenario's name.
    :param group: ``'paper'`` or ``'random'``.
    :param problem: the planning problem.
    :param q_start: joint angles (rad) at the start.
    :param q_goal: joint angles (rad) at the target.
    :param ga_overrides: the scenario's ``ga:`` overrides of a preset.
    :param unsolvable_by_construction: True when an argument independent of any planner shows
        that no collision-free path exists (the must-fail scenes).
    :param description: the scenario as plain data (for the JSON output).
    """

    name: str
    group: str
    problem: PlanningProblem
    q_start: FloatArray
    q_goal: FloatArray
    ga_overrides: dict[str, Any] = field(default_factory=dict)
    unsolvable_by_construction: bool = False
    description: dict[str, Any] = field(default_factory=dict)

    @property
    def weights(self) -> FloatArray:
        """Joint weights ``(mu, 1 - mu)`` of ``T``."""
        return joint_weights(self.problem.mu)


def task_from_problem(name: str, group: str, problem: PlanningProblem, *,
                      ga_overrides: dict[str, Any] | None = None,
                      unsolvable_by_construction: bool = False,
                      description: dict[str, Any] | None = None) -> Task:
    """
    Build a task, solving the inverse kinematics of both ends.

    :raises ValueError: when an end is unreachable or in collision (with trajga's margins):
        the benchmark compares searches, not input validation.
    """
    ends = []
    for which, xy in (('start', problem.start), ('target', problem.target)):
        outcome, reason, q = check_endpoint(problem.arm, problem.scene, xy, which,
                                            problem.endpoint_margin)
        if q is None:
            raise ValueError(f'{name}: {outcome.value}: {reason}')
        ends.append(q)
    return Task(name, group, problem, ends[0], ends[1], dict(ga_overrides or {}),
                unsolvable_by_construction, dict(description or {}))


def subdivide(q_path: ArrayLike, max_piece: float = MAX_PIECE) -> FloatArray:
    """
    Insert points on a joint polyline so that no joint moves more than ``max_piece`` per piece.

    :param q_path: joint angles (rad), shape ``(n, dof)``.
    :param max_piece: the largest joint change (rad) of one piece.
    :return: the same polyline with extra vertices, shape ``(m, dof)``, ``m >= n``.
    """
    q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
    if len(q_path) < 2:
        return q_path.copy()
    steps = np.diff(q_path, axis=0)
    counts = np.maximum(1, np.ceil(np.max(np.abs(steps), axis=1) / max_piece)).astype(int)
    pieces = [q_path[:1]]
    for a, step, count in zip(q_path[:-1], steps, counts):
        pieces.append(a + np.linspace(0.0, 1.0, count + 1)[1:, None] * step)
    return np.concatenate(pieces)


def polyline_is_safe(problem: PlanningProblem, q_path: ArrayLike, margin: float = 0.0,
                     max_piece: float = MAX_PIECE) -> bool:
    """
    Certify a joint polyline executed piecewise linearly: limits, then the continuous check.

    :param problem: gives the arm (limits, link lengths) and the scene.
    :param q_path: joint angles (rad), shape ``(n, dof)``.
    :param margin: extra distance (m) beyond the clearance.
    :return: True when every vertex is inside the limits (a straight segment between two such
        vertices stays inside: the limits are a box) and every piece is certified.
    """
    q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
    if not np.all(problem.arm.within_limits(q_path)):
        return False
    dense = subdivide(q_path, max_piece)
    if len(dense) == 1:
        dense = np.concatenate([dense, dense])
    return bool(np.all(interval_safety_axis_first(dense.T, problem.arm.link_lengths,
                                                  problem.scene, margin)))


def path_cost(problem: PlanningProblem, q_path: ArrayLike) -> float:
    """``T`` (rad) of a joint path, weights ``(mu, 1 - mu)`` (eq. 6, 7)."""
    q_path = np.asarray(q_path, dtype=float)
    return float(joint_motion_cost_axis_first(q_path.T, joint_weights(problem.mu)))


def verify_path(task: Task, q_path: ArrayLike) -> tuple[bool, str]:
    """
    Judge a claimed path with the independent checker: ends, limits, clearance, sweeps.

    :param task: the scenario.
    :param q_path: the joint path (rad), shape ``(n, dof)``, executed piecewise linearly.
    :return: ``(valid, why not)``; the reason is empty when valid.
    """
    q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
    problem = task.problem
    if len(q_path) == 0 or not np.all(np.isfinite(q_path)):
        return False, 'empty or non-finite path'
    if np.max(np.abs(q_path[0] - task.q_start)) > ENDPOINT_TOLERANCE \
            or np.max(np.abs(q_path[-1] - task.q_goal)) > ENDPOINT_TOLERANCE:
        return False, 'does not join the start to the target'
    limits = problem.arm.joint_limits
    if np.any(q_path < limits[:, 0] - 1e-9) or np.any(q_path > limits[:, 1] + 1e-9):
        return False, 'leaves the joint limits'
    too_close, crossings = independent_check.path_violations(
        q_path, problem.arm.link_lengths, problem.scene.obstacles, problem.scene.clearance)
    if too_close or crossings:
        return False, f'{too_close} dense samples inside the clearance, {crossings} sweeps'
    return True, ''
