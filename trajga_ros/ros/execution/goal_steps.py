"""
Two steps of an executed goal, apart from the node: waiting for the controller, wording the end.

:func:`await_controller` waits (bounded, polled: the match has no event) for a subscriber of
``joint_trajectory`` before a plan is sent, since a volatile command sent before the
controller's subscription is matched is lost; :func:`word_execution` says how a followed
execution ended (arrived, stopped early, or CONTROL_FAILED with the reasons a person needs).
"""

from __future__ import annotations

from collections.abc import Callable
import dataclasses
import time
from typing import Any

from trajga_ros.control.execution_monitor import Execution
from trajga_ros.core.outcome import Outcome
from trajga_ros.ros.execution.execution import ExecutionFollower, GoalRun
from trajga_ros.ros.requests.request import START_TOLERANCE

#: Seconds between two looks at ``joint_trajectory``'s subscribers.
CONTROLLER_POLL = 0.05


def await_controller(subscribers: Callable[[], int], run: GoalRun, timeout: float) -> bool:
    """
    Wait (up to ``timeout`` s) for a subscriber of ``joint_trajectory``; a cancel ends it.

    :param subscribers: returns how many subscriptions the command topic has.
    :return: True when there is one.
    """
    deadline = time.monotonic() + timeout
    while subscribers() == 0:
        if run.goal_handle.is_cancel_requested:
            run.interrupt(Outcome.CANCELED, 'canceled by the client')
        if run.interruption is not None or time.monotonic() > deadline:
            return False
        time.sleep(CONTROLLER_POLL)
    return True


def word_execution(logger: Any, call: Any, result: Any, follower: ExecutionFollower,
                   verdict: Any, heard: bool, note: str = '') -> tuple[Any, bool]:
    """
    Word how a followed execution ended: arrived, stopped early (``note``: the stop) or not.

    :param logger: the node's logger (the outcome is logged).
    :param call: the request (:class:`~trajga_ros.ros.requests.request.Request`).
    :param result: its plan (:class:`~trajga_ros.planning.PlanResult`).
    :param verdict: the follower's last verdict (its state, progress, reason).
    :param heard: whether ``joint_trajectory`` had a subscriber when the plan was sent.
    :return: the result (CONTROL_FAILED or the stop's outcome when it did not arrive) and
        whether the arm arrived.
    """
    if verdict.state is Execution.ARRIVED:
        logger.info(f'request {call.number} ({call.source}): executed, the arm arrived')
        return result, True
    if follower.stopped is not None:
        outcome, why = follower.stopped
        reason = f'{why} at {100 * verdict.progress:.0f}% of the execution{note}'
    else:
        outcome, reason = Outcome.CONTROL_FAILED, verdict.reason
        if follower.start_offset > START_TOLERANCE:
            reason += (f"; the trajectory started {follower.start_offset:.3f} rad from the "
                       f"arm's state, which a controller may refuse")
        if not heard:
            reason += ('; nobody subscribed joint_trajectory when the plan was sent (is the '
                       "arm's controller running?)")
    logger.warning(f'request {call.number} ({call.source}): execution: '
                   f'{outcome.name}: {reason}')
    return dataclasses.replace(result, outcome=outcome, reason=reason, note=''), False
