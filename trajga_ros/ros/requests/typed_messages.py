"""
The typed interface's messages: a goal read into a request, a result and feedback written out.

The ``plan_trajectory`` action's goal and the ``compute_trajectory`` service's request share
their fields (``trajga_interfaces``; docs/ros.md, "How to ask for a plan"), so one reader,
:func:`read_typed`, fills a :class:`~trajga_ros.ros.requests.request.Request` from either, through
the readers of the older services (same frames, same refusals): the goal and the start in the
planning frame (an empty frame is the planning frame), or the start from the arm's latest
joint state; the goal's obstacles added to the latest ``obstacles`` list unless it is ignored;
a preset and a budget of the request's own. :func:`fill_result` writes what the action's result
and the service's response share; the feedback builders write the action's feedback. No node
here: unit-tested without a graph.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
import math
from typing import Any

from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point
import numpy as np
from trajga_interfaces.action import PlanTrajectory
from trajga_interfaces.msg import PlanOutcome
from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import GAConfig, PRESETS
from trajga_ros.planning import PlanResult
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.requests.inputs import Snapshot
from trajga_ros.ros.requests.progress import Progress
from trajga_ros.ros.requests.request import (
    FloatArray,
    pose_xy,
    read_current_start,
    read_obstacles,
    Request,
    RequestRefused,
)
from trajga_ros.ros.support.parameters import PlannerSettings

#: Feedback states.
PLANNING, EXECUTING, REPLANNING = 'PLANNING', 'EXECUTING', 'REPLANNING'


def request_config(settings: PlannerSettings, values: Mapping[str, Any], preset: str,
                   max_planning_time: float) -> GAConfig | None:
    """
    Return a request's own GA settings: another preset or budget, the GA parameters on top.

    :param settings: the node's settings.
    :param values: the node's parameter values, by name (the GA overrides among them).
    :param preset: ``''`` for the node's ``preset`` parameter, else ``paper`` or ``default``.
    :param max_planning_time: s; 0 for the node's ``max_planning_time`` parameter.
    :return: the GA settings, or None when the request takes the node's.
    :raises RequestRefused: INVALID_INPUT for an unknown preset or a negative, NaN or
        infinite budget (or a preset the GA parameters do not fit).
    """
    if not math.isfinite(max_planning_time) or max_planning_time < 0.0:
        raise RequestRefused(Outcome.INVALID_INPUT,
                             f'max_planning_time must be a finite number of seconds >= 0 (0 '
                             f"takes the node's {settings.max_planning_time:g} s), got "
                             f'{max_planning_time}')
    preset = preset.strip()
    if preset and preset not in PRESETS:
        raise RequestRefused(Outcome.INVALID_INPUT,
                             f'unknown preset {preset!r}: known presets are '
                             f"{', '.join(map(repr, sorted(PRESETS)))} ('' takes the node's "
                             f'{settings.preset!r})')
    if not preset and max_planning_time == 0.0:
        return None
    changed = dict(values, preset=preset or settings.preset,
                   max_planning_time=max_planning_time or settings.max_planning_time)
    try:
        return PlannerSettings.from_values(changed).ga
    except ValueError as exc:
        raise RequestRefused(Outcome.INVALID_INPUT, f'the GA parameters do not fit: {exc}') \
            from None


def points_xy(points: Sequence[Point]) -> FloatArray:
    """
    Read point obstacles (m) given as ``geometry_msgs/Point``, shape ``(n, 2)``.

    :raises RequestRefused: INVALID_INPUT naming the first point with a NaN or inf.
    """
    xyz = np.array([[p.x, p.y, p.z] for p in points], dtype=float).reshape(-1, 3)
    bad = ~np.all(np.isfinite(xyz), axis=1)
    if np.any(bad):
        i = int(np.argmax(bad))
        raise RequestRefused(Outcome.INVALID_INPUT,
                             f'goal obstacles: obstacle {i} has a non-finite value (NaN or '
                             f'inf): {xyz[i].tolist()}')
    return xyz[:, :2].copy()


def read_typed(request: Request, msg: Any, inputs: Snapshot,
               values: Mapping[str, Any]) -> None:
    """
    Read an action goal or a ``compute_trajectory`` request into ``request``.

    :param msg: ``PlanTrajectory.Goal`` or ``ComputeTrajectory.Request``.
    :param inputs: the latest messages of the input topics.
    :param values: the node's parameter values (for a preset or budget of the request's own).
    :raises RequestRefused: with the outcome and reason of a bad input; a start from a missing
        or old joint state is START_STATE_STALE.
    """
    settings = request.settings
    for field in ('goal_joints', 'start_joints'):
        if getattr(msg, field).name:  # not ignored silently: the two-link arm takes poses
            raise RequestRefused(Outcome.INVALID_INPUT,
                                 f'{field} is for a serial arm from robot_description; the '
                                 f'two-link arm takes goal and start poses')
    if getattr(msg, 'collision_objects', ()):  # the two-link arm's obstacles are points
        raise RequestRefused(Outcome.INVALID_INPUT,
                             'collision_objects are for a serial arm from robot_description; '
                             'the two-link arm takes point obstacles')
    request.ga = request_config(settings, values, msg.preset, msg.max_planning_time)
    request.target = pose_xy(msg.goal, 'goal', settings)
    if msg.use_current_state:
        read_current_start(request, inputs, Outcome.START_STATE_STALE,
                           'use_current_state is true')
    else:
        request.start = pose_xy(msg.start, 'start', settings)
        request.start_source = 'request'
    given = points_xy(msg.obstacles)
    if msg.ignore_obstacles_topic:
        request.obstacles = given
    else:
        read_obstacles(request, inputs.obstacles)
        request.obstacles = np.concatenate([request.obstacles, given])


def outcome_msg(outcome: Outcome, reason: str = '') -> PlanOutcome:
    """Build the ``PlanOutcome`` of an outcome: its constant, its name and the reason."""
    return PlanOutcome(code=getattr(PlanOutcome, outcome.name), name=outcome.name,
                       reason=reason)


def fill_result(msg: Any, request: Request, result: PlanResult, stamp: Time) -> Any:
    """
    Fill the fields the action's result and the service's response share.

    The trajectory (in the arm's joint convention, joint signs applied, ``header.stamp`` zero
    as a command) and the end-effector path are filled only on success; the cost (rad),
    planning time (s) and generations are the plan's, also when its execution failed.

    :param msg: ``PlanTrajectory.Result`` or ``ComputeTrajectory.Response``.
    :param stamp: the stamp of the path.
    :return: ``msg``.
    """
    msg.outcome = outcome_msg(result.outcome, result.reason)
    msg.request_id = request.number
    msg.cost = float(result.cost)
    msg.planning_time = float(result.plan_time_s)
    msg.generations = int(result.generations)
    if result.outcome is Outcome.SUCCEEDED and result.trajectory is not None:
        settings = request.settings
        msg.trajectory = conversions.trajectory_to_msg(result.trajectory, request.joint_names,
                                                       settings.frame_id, request.joint_signs)
        msg.path = request.tip_path(result, stamp) if request.chain is not None else \
            conversions.ee_path_to_path(result.ee_path, settings.frame_id, stamp,
                                        result.joint_path.sum(axis=1))
    return msg


def planning_feedback(progress: Progress | None, max_generations: int,
                      elapsed: float) -> PlanTrajectory.Feedback:
    """
    Build the feedback of a goal being planned.

    :param progress: the GA's latest progress, None before its first generation.
    :param max_generations: generations the GA runs at most.
    :param elapsed: s since the goal was accepted.
    """
    feedback = PlanTrajectory.Feedback(state=PLANNING, max_generations=int(max_generations),
                                       best_cost=math.inf, elapsed=float(elapsed))
    if progress is not None:
        feedback.generation = int(progress.generation)
        feedback.best_cost = float(progress.best_cost)
        feedback.feasible = bool(progress.feasible)
    return feedback


def execution_feedback(result: PlanResult, max_generations: int, progress: float,
                       elapsed: float) -> PlanTrajectory.Feedback:
    """
    Build the feedback of a goal being executed: the plan's figures and the progress.

    :param result: the plan being executed.
    :param progress: 0..1 of the execution.
    :param elapsed: s since the goal was accepted.
    """
    return PlanTrajectory.Feedback(state=EXECUTING, generation=int(result.generations),
                                   max_generations=int(max_generations),
                                   best_cost=float(result.cost), feasible=True,
                                   elapsed=float(elapsed),
                                   progress=float(min(max(progress, 0.0), 1.0)))


def replanning_feedback(progress: Progress | None, max_generations: int,
                        elapsed: float) -> PlanTrajectory.Feedback:
    """
    Build the feedback of a goal that stops and replans (the stop, then the new plan's GA).

    :param progress: the new plan's latest progress, None while the arm stops.
    """
    feedback = planning_feedback(progress, max_generations, elapsed)
    feedback.state = REPLANNING
    return feedback
