"""
The verdict on a task-space request before any search: the chain, the ends, the elbow branch.

A robot that is not a planar revolute chain, or a goal with an orientation, is INVALID_INPUT. A
start outside the joint limits is START_UNREACHABLE, one nearer than the clearance to an
obstacle or to the robot itself START_IN_COLLISION; a joint goal likewise (GOAL_UNREACHABLE,
GOAL_IN_COLLISION). A position goal farther from joint 1 than ``sum L_i``, or nearer than
``max(0, 2 max L_i - sum L_i)``, is GOAL_UNREACHABLE (no configuration reaches it). The elbow
branch of links 1 and 2, ``sign(sin e)`` with ``e = a_2 - a_1``, is the start's; when the start's
arm is stretched or folded (``|sin e|`` below :data:`STRETCHED`) the goal's, else ``+1``. A joint
goal on the other branch is NO_VALID_PATH: a path that keeps one branch cannot reach it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.outcome import Outcome
from trajga_ros.planning.joint_space.problem import JointSpaceProblem
from trajga_ros.planning.task_space_chain.geometry import PlanarChain
from trajga_ros.robot import PoseGoal

FloatArray = NDArray[np.float64]

#: ``|sin e|`` below this: the elbow is stretched or folded, on both branches at once.
STRETCHED = 1e-6


@dataclass
class Ends:
    """
    The checked request: an outcome (SUCCEEDED when planning may go on) and what it needs.

    :ivar chain: the planar chain.
    :ivar goal: the goal configuration ``(n,)`` (rad), or the goal tip ``(2,)`` (m).
    :ivar branch: the elbow branch, +1 or -1.
    :ivar spare: clearance (m) of the ends beyond the asked one (the start's for a position goal).
    """

    outcome: Outcome
    reason: str = ''
    chain: PlanarChain | None = None
    goal: FloatArray | None = None
    branch: float = 1.0
    spare: float = 0.0


def _show(q: FloatArray) -> str:
    return '[' + ', '.join(f'{v:.4g}' for v in q) + ']'


def _limits(problem: JointSpaceProblem, q: FloatArray, what: str) -> str:
    robot = problem.robot
    limits = np.asarray(robot.joint_limits, dtype=float)
    outside = np.flatnonzero((q < limits[:, 0]) | (q > limits[:, 1]))
    parts = [f'{robot.joint_names[i]} = {q[i]:.4g} not in [{limits[i, 0]:.4g}, '
             f'{limits[i, 1]:.4g}]' for i in outside]
    return f'the {what} {_show(q)} is outside the joint limits: {"; ".join(parts)}'


def _collision(problem: JointSpaceProblem, q: FloatArray, what: str, distance: float) -> str:
    text = (f'the {what} {_show(q)} is {distance * 1000:.2f} mm from collision, less than the '
            f'clearance {problem.clearance * 1000:.2f} mm')
    namer = getattr(problem.robot, 'colliding_pairs', None)
    if namer is not None:
        names = [str(p) for p in namer(q, problem.obstacles, problem.clearance)]
        if names:
            text += ': ' + ', '.join(names[:4]) + (' ...' if len(names) > 4 else '')
    return text


def check_ends(problem: JointSpaceProblem) -> Ends:
    """Judge the chain, the start, the goal and the branch (module docstring)."""
    robot, start = problem.robot, problem.start
    try:
        chain = PlanarChain.of(robot)
    except ValueError as error:
        return Ends(Outcome.INVALID_INPUT, str(error))
    goal = problem.goal
    if isinstance(goal, PoseGoal) and goal.orientation is not None:
        return Ends(Outcome.INVALID_INPUT, 'the task-space form takes position goals for '
                    'planar chains, not orientations (the joint-space form takes them)')
    if not bool(robot.within_limits(start)):
        return Ends(Outcome.START_UNREACHABLE, _limits(problem, start, 'start'))
    start_distance = float(robot.clearance(start, problem.obstacles))
    if start_distance < problem.clearance:
        return Ends(Outcome.START_IN_COLLISION,
                    _collision(problem, start, 'start', start_distance))
    start_elbow = float(np.sin(chain.elbow(start)))
    if isinstance(goal, PoseGoal):
        tip = np.asarray(goal.position, dtype=float)[:2]
        distance = float(np.linalg.norm(tip - chain.origin))
        inner = max(0.0, 2 * float(np.max(chain.lengths)) - chain.reach)
        if distance > chain.reach + goal.tolerance or distance < inner - goal.tolerance:
            return Ends(Outcome.GOAL_UNREACHABLE,
                        f'the goal position is {distance:.4g} m from joint 1, outside the '
                        f"chain's reach [{inner:.4g}, {chain.reach:.4g}] m")
        branch = 1.0 if abs(start_elbow) < STRETCHED else float(np.sign(start_elbow))
        return Ends(Outcome.SUCCEEDED, chain=chain, goal=tip, branch=branch,
                    spare=start_distance - problem.clearance)
    if not bool(robot.within_limits(goal)):
        return Ends(Outcome.GOAL_UNREACHABLE, _limits(problem, goal, 'goal'))
    goal_distance = float(robot.clearance(goal, problem.obstacles))
    if goal_distance < problem.clearance:
        return Ends(Outcome.GOAL_IN_COLLISION, _collision(problem, goal, 'goal', goal_distance))
    goal_elbow = float(np.sin(chain.elbow(goal)))
    if abs(start_elbow) >= STRETCHED:
        branch = float(np.sign(start_elbow))
        if abs(goal_elbow) >= STRETCHED and np.sign(goal_elbow) != branch:
            return Ends(Outcome.NO_VALID_PATH,
                        'the goal has its elbow (joints 1-2) on the other branch than the '
                        "start's: the task-space form keeps one branch along the path (the "
                        'joint-space form plans such motions)', chain=chain)
    else:
        branch = 1.0 if abs(goal_elbow) < STRETCHED else float(np.sign(goal_elbow))
    spare = min(start_distance, goal_distance) - problem.clearance
    return Ends(Outcome.SUCCEEDED, chain=chain, goal=np.asarray(goal, dtype=float),
                branch=branch, spare=spare)
