"""
A serial arm's plan checked again, before it is sent, against the scene as it is now.

A request reads its obstacles when it arrives (:func:`~.chain_request.chain_obstacles`); the
scene topics may change while it is planned (collision objects that a client published just
before its goal, whose callbacks had not run yet; a new cloud). Before a plan is executed,
:func:`stale_reason` assembles the request's obstacles again and, when they differ, certifies
the planned joint path against them (the robot's continuous certificate, with the request's
clearance): a path that meets what arrived is not sent (the caller plans again). No node here.
"""

from __future__ import annotations

from collections.abc import Callable
import dataclasses
from typing import Any

import numpy as np
from trajga_ros.core.outcome import Outcome
from trajga_ros.planning import PlanResult
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.ros.requests.chain_request import chain_obstacles, SceneSnapshot
from trajga_ros.ros.requests.inputs import Snapshot
from trajga_ros.ros.requests.job import without_path
from trajga_ros.ros.requests.request import Request, RequestRefused

#: How many times a goal is planned again when its scene changed under its plan.
SCENE_REPLANS = 3


def same_obstacles(a: Obstacles, b: Obstacles) -> bool:
    """Return True when two scenes hold the same obstacles (m), kind by kind, exactly."""
    return a is b or all(np.array_equal(getattr(a, f.name), getattr(b, f.name))
                         for f in dataclasses.fields(Obstacles))


def stale_reason(call: Request, result: PlanResult, msg: Any, inputs: Snapshot,
                 scene: SceneSnapshot | None) -> str:
    """
    Say why a chain request's successful plan must not be sent now ('' when it may be).

    :param call: the request, read (``chain``, ``chain_obstacles``, ``settings``).
    :param result: its successful result (``joint_path``, read as straight segments).
    :param msg: the goal message it was read from (its obstacles and objects).
    :param inputs: the latest input messages (the ``obstacles`` topic).
    :param scene: the node's scene inputs (:data:`~.chain_request.SceneSnapshot`).
    :return: '' when the scene is unchanged or the path is certified in the new one; else the
        reason (a person reads it in the log and, after the last replan, in the outcome).
    """
    if call.chain is None or call.chain_obstacles is None or len(result.joint_path) < 2:
        return ''
    try:
        now = chain_obstacles(call, msg, inputs, scene)
    except RequestRefused as refused:  # a message that was fine became unreadable: keep it
        return f'the scene can no longer be read: {refused.reason}'
    if same_obstacles(now, call.chain_obstacles):
        return ''
    certified = call.chain.robot.certify(np.asarray(result.joint_path, dtype=float), now,
                                         float(call.settings.clearance))
    if bool(np.all(certified)):
        call.chain_obstacles = now
        return ''
    first = int(np.argmin(certified))
    return (f'the scene changed while the plan was made ({now.count} obstacles now, '
            f'{call.chain_obstacles.count} when the request was read) and the path meets it '
            f'(segment {first} of {len(certified)})')


def plan_in_current_scene(call: Request, result: PlanResult, msg: Any,
                          plan_again: Callable[[], tuple[Request, PlanResult, bool]],
                          inputs: Callable[[], Snapshot], scene: SceneSnapshot | None,
                          log: Callable[[str], None]) -> tuple[Request, PlanResult, bool]:
    """
    Keep planning an executed goal until its plan is free in the scene as it is now.

    A success to be executed (``call.follow``) whose scene changed under it and whose path
    meets the new scene (:func:`stale_reason`) is planned again (logged), at most
    :data:`SCENE_REPLANS` times; then it becomes NO_VALID_PATH with the reason.

    :param plan_again: reads and plans the goal anew: ``(call, result, refused)``.
    :param inputs: returns the latest input messages.
    :param log: takes a warning line.
    :return: the request and result to answer with, and whether the last read was refused.
    """
    for replans in range(SCENE_REPLANS + 1):
        if result.outcome is not Outcome.SUCCEEDED or not call.follow:
            break
        stale = stale_reason(call, result, msg, inputs(), scene)
        if not stale:
            break
        if replans == SCENE_REPLANS:
            return call, without_path(result, Outcome.NO_VALID_PATH,
                                      f'{stale}, after {replans} plans more'), False
        log(f'request {call.number}: {stale}: planned again')
        call, result, refused = plan_again()
        if refused:
            return call, result, True
    return call, result, False
