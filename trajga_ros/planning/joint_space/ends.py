"""
The verdict on a request's two ends before any search: limits, collisions, inverse kinematics.

A start outside the limits is START_UNREACHABLE, one too close to an obstacle or to the robot
itself START_IN_COLLISION (naming the pairs when the robot offers ``colliding_pairs``); likewise
for a joint-space goal (GOAL_UNREACHABLE, GOAL_IN_COLLISION). A pose goal goes through the
robot's inverse kinematics: no configuration is GOAL_UNREACHABLE with how close it got, only
colliding ones GOAL_IN_COLLISION; the free ones are returned, least straight-line ``T`` first.
"""

from __future__ import annotations

from dataclasses import dataclass
import inspect
import time
from typing import Callable

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.outcome import Outcome
from trajga_ros.planning.joint_space.problem import JointSpaceProblem
from trajga_ros.robot import PoseGoal

FloatArray = NDArray[np.float64]


@dataclass
class Ends:
    """
    The checked ends: an outcome (SUCCEEDED when planning may go on) and the configurations.

    :ivar goals: free goal configurations ``(g, n)``, least straight-line ``T`` first.
    :ivar spare: least clearance (m) of the start and of each goal beyond the asked one, ``(g,)``.
    """

    outcome: Outcome
    reason: str = ''
    goals: FloatArray | None = None
    spare: FloatArray | None = None


def _show(q: FloatArray) -> str:
    return '[' + ', '.join(f'{value:.4g}' for value in q) + ']'


def limits_reason(problem: JointSpaceProblem, q: FloatArray, what: str) -> str:
    """Which joint of ``q`` is outside its limits, in words."""
    robot = problem.robot
    limits = np.asarray(robot.joint_limits, dtype=float)
    outside = np.flatnonzero((q < limits[:, 0]) | (q > limits[:, 1]))
    parts = [f'{robot.joint_names[i]} = {q[i]:.4g} not in [{limits[i, 0]:.4g}, '
             f'{limits[i, 1]:.4g}]' for i in outside]
    return f'the {what} {_show(q)} is outside the joint limits: {"; ".join(parts)}'


def collision_reason(problem: JointSpaceProblem, q: FloatArray, what: str,
                     distance: float) -> str:
    """Say how close ``q`` is to collision (m) and, when the robot names them, which pairs."""
    robot = problem.robot
    text = (f'the {what} {_show(q)} is {distance * 1000:.2f} mm from collision, less than '
            f'the clearance {problem.clearance * 1000:.2f} mm')
    namer = getattr(robot, 'colliding_pairs', None)
    if namer is not None:
        pairs = namer(q, problem.obstacles, problem.clearance)
        names = [' - '.join(map(str, pair)) if isinstance(pair, (tuple, list)) else str(pair)
                 for pair in pairs]
        if names:
            text += ': ' + ', '.join(names[:4]) + (' ...' if len(names) > 4 else '')
    return text


def _takes_deadline(function: Callable[..., object]) -> bool:
    """Tell whether ``function`` takes ``deadline`` and ``clock`` keywords."""
    try:
        names = inspect.signature(function).parameters
    except (TypeError, ValueError):
        return False
    return 'deadline' in names and 'clock' in names


def check_ends(problem: JointSpaceProblem, deadline: float | None = None,
               clock: Callable[[], float] = time.perf_counter) -> Ends:
    """
    Judge the start and the goal (module docstring).

    :param deadline: ``clock()`` value (s) the inverse kinematics should end by, passed to a
        robot whose ``inverse`` takes a ``deadline`` (and ``clock``) keyword; None: none.

    :raises NotImplementedError: from a robot without inverse kinematics for a pose goal, or
        one that cannot check the obstacles (the caller turns it into INVALID_INPUT).
    """
    robot, start = problem.robot, problem.start
    if not bool(robot.within_limits(start)):
        return Ends(Outcome.START_UNREACHABLE, limits_reason(problem, start, 'start'))
    start_distance = float(robot.clearance(start, problem.obstacles))
    if start_distance < problem.clearance:
        return Ends(Outcome.START_IN_COLLISION,
                    collision_reason(problem, start, 'start', start_distance))
    goal = problem.goal
    if isinstance(goal, PoseGoal):
        timed = {} if deadline is None or not _takes_deadline(robot.inverse) else {
            'deadline': deadline, 'clock': clock}
        found = robot.inverse(goal, seeds=start[None, :], **timed)
        goals = np.asarray(found.configurations, dtype=float).reshape(-1, problem.dof)
        if len(goals) == 0:
            angle = (f', the orientation within {np.degrees(found.angle_error):.2f} deg'
                     if goal.orientation is not None else '')
            return Ends(Outcome.GOAL_UNREACHABLE,
                        f'inverse kinematics found no configuration reaching the goal: it came '
                        f'within {found.position_error * 1000:.1f} mm of the position'
                        f'{angle} (tolerance {goal.tolerance * 1000:.3g} mm)')
        goals = goals[np.asarray(robot.within_limits(goals), dtype=bool)]
        if len(goals) == 0:
            return Ends(Outcome.GOAL_UNREACHABLE, 'inverse kinematics returned configurations '
                        'outside the joint limits only')
        what = 'goal configuration (from inverse kinematics)'
    else:
        goals = goal[None, :]
        if not bool(robot.within_limits(goal)):
            return Ends(Outcome.GOAL_UNREACHABLE, limits_reason(problem, goal, 'goal'))
        what = 'goal'
    distances = np.asarray(robot.clearance(goals, problem.obstacles), dtype=float)
    free = distances >= problem.clearance
    if not free.any():
        return Ends(Outcome.GOAL_IN_COLLISION,
                    collision_reason(problem, goals[0], what, float(distances[0])))
    goals, distances = goals[free], distances[free]
    order = np.argsort(np.abs(goals - start) @ problem.weights, kind='stable')
    spare = np.minimum(start_distance, distances[order]) - problem.clearance
    return Ends(Outcome.SUCCEEDED, '', goals[order], spare)
