"""
The verdict on a task-space request before any search: the chain, the ends, the elbow branch.

A robot that is not a planar revolute chain, or a goal with an orientation, is INVALID_INPUT. A
start outside the joint limits is START_UNREACHABLE, one nearer than the clearance to an
obstacle or to the robot itself START_IN_COLLISION; a joint goal likewise (GOAL_UNREACHABLE,
GOAL_IN_COLLISION). A position goal farther from joint 1 than ``sum L_i``, or nearer than
``max(0, 2 max L_i - sum L_i)``, is GOAL_UNREACHABLE (no configuration reaches it).

Then the *pairs*: every two joints ``u < v`` the inverse kinematics may solve in closed form
(:meth:`~.geometry.PlanarChain.inverse`), each with its branch ``sign(sin e)``
(:meth:`~.geometry.PlanarChain.elbow`), the start's, or the goal's where the start's is
stretched or folded (``|sin e|`` below :data:`STRETCHED`), else ``+1``; and the pair of joints 1
and 2 with the absolute angles of links 3 .. n as the redundancy, whose branch is that of
:meth:`~.geometry.PlanarChain.link_elbow`. A path keeps the branch of its pair, so a pair on
whose branch a joint goal differs from the start is left out; when none is left the request is
NO_VALID_PATH. They are listed by how far from stretched or folded the ends are on them (the
least ``|sin e|`` of the two ends), largest first.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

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
    :ivar pairs: ``[((u, v), branch, absolute), ...]`` the pairs a path may keep (module
        docstring).
    :ivar spare: clearance (m) of the ends beyond the asked one (the start's for a position goal).
    """

    outcome: Outcome
    reason: str = ''
    chain: PlanarChain | None = None
    goal: FloatArray | None = None
    pairs: list[tuple[tuple[int, int], float, bool]] = field(default_factory=list)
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
    if isinstance(goal, PoseGoal):
        tip = np.asarray(goal.position, dtype=float)[:2]
        distance = float(np.linalg.norm(tip - chain.origin))
        inner = max(0.0, 2 * float(np.max(chain.lengths)) - chain.reach)
        if distance > chain.reach + goal.tolerance or distance < inner - goal.tolerance:
            return Ends(Outcome.GOAL_UNREACHABLE,
                        f'the goal position is {distance:.4g} m from joint 1, outside the '
                        f"chain's reach [{inner:.4g}, {chain.reach:.4g}] m")
        return Ends(Outcome.SUCCEEDED, chain=chain, goal=tip, pairs=pairs(chain, start, None),
                    spare=start_distance - problem.clearance)
    if not bool(robot.within_limits(goal)):
        return Ends(Outcome.GOAL_UNREACHABLE, _limits(problem, goal, 'goal'))
    goal_distance = float(robot.clearance(goal, problem.obstacles))
    if goal_distance < problem.clearance:
        return Ends(Outcome.GOAL_IN_COLLISION, _collision(problem, goal, 'goal', goal_distance))
    found = pairs(chain, start, np.asarray(goal, dtype=float))
    if not found:
        return Ends(Outcome.NO_VALID_PATH,
                    'for every two joints the task-space form may solve in closed form, the '
                    "goal is on the other branch than the start's (a path keeps that branch; "
                    'the joint-space form plans such motions)', chain=chain)
    return Ends(Outcome.SUCCEEDED, chain=chain, goal=np.asarray(goal, dtype=float), pairs=found,
                spare=min(start_distance, goal_distance) - problem.clearance)


def pairs(chain: PlanarChain, start: FloatArray, goal: FloatArray | None
          ) -> list[tuple[tuple[int, int], float, bool]]:
    """
    List the pairs a path from ``start`` to a joint ``goal`` (or a position goal) may keep.

    :return: ``[((u, v), branch, absolute), ...]``, best first (module docstring).
    """
    found = []
    kinds = [(pair, False) for pair in combinations(range(chain.n), 2)]
    for pair, absolute in kinds + ([((0, 1), True)] if chain.n > 2 else []):
        def elbow(q: FloatArray) -> float:
            return float(np.sin(chain.link_elbow(q) if absolute else chain.elbow(q, pair)))
        at_start = elbow(start)
        at_goal = at_start if goal is None else elbow(goal)
        if abs(at_start) >= STRETCHED and abs(at_goal) >= STRETCHED \
                and np.sign(at_start) != np.sign(at_goal):
            continue
        sine = at_start if abs(at_start) >= STRETCHED else at_goal
        branch = 1.0 if abs(sine) < STRETCHED else float(np.sign(sine))
        found.append((min(abs(at_start), abs(at_goal)), pair, branch, absolute))
    found.sort(key=lambda entry: -entry[0])
    return [(pair, branch, absolute) for _, pair, branch, absolute in found]
