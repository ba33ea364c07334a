"""What a joint-space plan reports: a certified path found, the result filled in from it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import time_parameterise
from trajga_ros.ga import GAResult
from trajga_ros.planning.joint_space.budget import Budget
from trajga_ros.planning.joint_space.problem import JointSpaceProblem
from trajga_ros.planning.result import PlanResult, success_note

FloatArray = NDArray[np.float64]

#: The note of a success, by the path's source.
NOTES = {
    'straight_joint_motion': 'the straight joint motion is collision-free: no path has a '
                             'lower T',
    'seed_polished': "a seed within 0.5 % of the straight line's T, polished (no GA ran)",
    'rrt_connect_smoothed': "the smooth path through a certified RRT-Connect path's "
                            'waypoints, polished (no GA ran)',
    'seeded_ga': 'the GA found this path once seeded with a certified RRT-Connect path',
    'rrt_connect': 'this is a certified RRT-Connect path, shortcut (not a Hermite curve): the '
                   'smooth model could not follow it',
}


@dataclass
class Found:
    """A certified path: its joint path ``(N, n)``, ``T`` (rad), source and interior points."""

    path: FloatArray
    cost: float
    source: str
    interior: FloatArray
    ga: GAResult | None = None


def report(result: PlanResult, problem: JointSpaceProblem, found: Found, ga: GAResult | None,
            budget: Budget) -> PlanResult:
    """
    Fill in a success: path, tip path, cost, trajectory (timed apart) and a note.

    :param ga: the plan's first GA run, reported when the path's own search ran none.
    """
    result.path_source = found.source
    result.joint_path = found.path
    result.ee_path = np.asarray(problem.robot.tip_position(found.path), dtype=float)
    result.cost = float(problem.cost(found.path)) if len(found.path) > 1 else 0.0
    result.interior_points = found.interior
    result.ga = found.ga or ga
    result.plan_time_s = budget.elapsed()
    timing_started = budget.clock()
    result.trajectory = time_parameterise(found.path, problem.max_velocity,
                                          problem.max_acceleration)
    result.timing_time_s = budget.clock() - timing_started
    result.note = success_note(NOTES.get(found.source, ''), result.ga)
    result.outcome, result.reason = Outcome.SUCCEEDED, ''
    return result


def finish(result: PlanResult, outcome: Outcome, reason: str, budget: Budget) -> PlanResult:
    """Fill in the outcome, its reason and the plan time (s) of a plan without a path."""
    result.outcome, result.reason = outcome, reason
    result.plan_time_s = budget.elapsed()
    return result
