"""
Following a serial arm's execution, and stopping it when its goal is canceled or preempted.

A chain's trajectory is followed by the same
:class:`~trajga_ros.ros.execution.execution.ExecutionFollower` as the two-link arm's (its joints
picked from ``joint_states`` by name, any number of them). What differs is the stop: the
two-link arm brakes along its path (:func:`~trajga_ros.ros.execution.replan_stop.halt`); a
chain brakes along its own joint velocity, every joint within its acceleration limit, all
ending together (:func:`~trajga_ros.control.replan_brake.braking_straight`), after going on for
the joint state's age plus :data:`~trajga_ros.ros.execution.replan_stop.STOP_LATENCY` (the
message is stamped with the state's time, so the controller takes it up where the arm is). The
stop is certified against the request's obstacles (the log says when it is not).
Replanning while a chain moves is not implemented: such a goal executes without it and the log
says so.
"""

from __future__ import annotations

from collections.abc import Callable
import time
from typing import Any

import numpy as np
from trajga_ros.control.execution_monitor import Execution
from trajga_ros.control.replan_brake import braking_straight
from trajga_ros.core.outcome import Outcome
from trajga_ros.planning import PlanResult
from trajga_ros.ros.execution.execution import Braking, ExecutionFollower
from trajga_ros.ros.execution.replan_stop import STOP_LATENCY
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.requests.progress import PROGRESS_PERIOD
from trajga_ros.ros.requests.typed_messages import execution_feedback

#: Seconds between two feedback messages while executing (as the GA's progress: 5 Hz).
FEEDBACK_PERIOD = PROGRESS_PERIOD


def chain_halt(interface: Any, run: Any, call: Any, follower: ExecutionFollower) -> str:
    """
    Stop a chain arm along its own velocity: its goal was canceled or preempted while EXECUTING.

    Sent only when the following was stopped by the goal's own interruption and nothing else
    was sent to the arm since (as :func:`~trajga_ros.ros.execution.replan_stop.halt`).

    :param interface: the typed interface (``node``, ``path``, ``command``).
    :return: what the goal's reason adds ('' when no stop was sent).
    """
    try:
        executions = interface.path.executions
        if run.interruption is None or follower.stopped != run.interruption \
                or executions.current is not follower:
            return ''
        msg = interface.path.inputs.snapshot().joint_state
        try:
            q, qd = conversions.joint_state_positions(msg, call.joint_names) \
                if msg is not None else (None, None)
        except ValueError:
            q = qd = None
        if q is None:
            return (': the arm could not be stopped (no joint state to stop it from): it goes on '
                    'to the last point of the trajectory')
        qd = np.zeros_like(q) if qd is None else qd
        stamped = conversions.nanoseconds_from_time(msg.header.stamp)
        age = (interface.node.get_clock().now().nanoseconds - stamped) * 1e-9
        cruise = STOP_LATENCY + (age if 0.0 <= age < 1.0 else 0.0)
        problem = call.problem
        stop = braking_straight(q, qd, problem.max_acceleration, cruise=cruise)
        safe = bool(np.all(problem.robot.certify(stop.q, problem.obstacles, problem.clearance))) \
            if len(stop.q) > 1 else bool(problem.robot.clearance(q, problem.obstacles)
                                         >= problem.clearance)
        out = conversions.trajectory_to_msg(stop, call.joint_names, call.settings.frame_id)
        if stamped > 0:
            out.header.stamp = msg.header.stamp
        executions.finish(follower)
        interface.command.publish(out)
        executions.sent(call.number, 'stop', None, Braking(stop, time.monotonic()))
        interface.node.get_logger().warning(
            f'request {call.number}: {run.interruption[1]}: the arm is stopped along its own '
            f'velocity, at rest in {stop.duration:.2f} s'
            + ('' if safe else '; the stop is NOT certified clear of the obstacles'))
        return (f': the arm was stopped along its own velocity within the acceleration limits '
                f'(at rest in {stop.duration:.2f} s)')
    finally:
        run.settled()


def follow_chain(interface: Any, run: Any, call: Any, result: PlanResult,
                 follower: ExecutionFollower, heard: bool,
                 word: Callable[..., tuple[PlanResult, bool]]) -> tuple[PlanResult, bool]:
    """
    Follow a chain's execution to its end; stop the arm on a cancel or a newer goal.

    :param interface: the typed interface (``node``, ``path``, ``command``).
    :param word: words how the execution ended (the typed interface's, as for the two-link
        arm): ``word(call, result, follower, verdict, heard, note)``.
    :return: the result and whether the arm arrived.
    """
    note = ''
    try:
        if run.interruption is not None:
            follower.stop(*run.interruption)
        while True:
            if run.goal_handle.is_cancel_requested:
                run.interrupt(Outcome.CANCELED, 'canceled by the client')
            verdict = follower.wait(FEEDBACK_PERIOD)
            if follower.stopped is not None:
                note = chain_halt(interface, run, call, follower)
                break
            if verdict.state is not Execution.RUNNING:
                break
            run.goal_handle.publish_feedback(execution_feedback(
                result, call.config.generations, verdict.progress, run.elapsed))
    finally:
        run.settled()
        interface.path.executions.finish(follower)
    return word(call, result, follower, verdict, heard, note)
