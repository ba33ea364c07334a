"""
Following a serial arm's execution, and stopping it when its goal is canceled or preempted.

A chain's trajectory is followed by the same
:class:`~trajga_ros.ros.execution.execution.ExecutionFollower` as the two-link arm's (its joints
picked from ``joint_states`` by name, any number of them). What differs is the stop: the
chain's stop (:func:`chain_stop`) brakes along the path in joint space like the two-link arm's
(:func:`~trajga_ros.ros.execution.replan_stop.halt`), or along its own velocity when off it,
after going on for the joint state's age plus
:data:`~trajga_ros.ros.execution.replan_stop.STOP_LATENCY` (the message is stamped with the
state's time, so the controller takes it up where the arm is), and is certified with the
chain's own certificate against the request's obstacles (the log says when it is not).
Replanning while a chain moves is :mod:`trajga_ros.ros.execution.chain_replan`.
"""

from __future__ import annotations

from collections.abc import Callable
import time
from typing import Any

import numpy as np
from trajga_ros.control.execution_monitor import Execution
from trajga_ros.control.replan_brake import braking_along, braking_straight, path_rate
from trajga_ros.control.replan_curve import ControllerCurve, locate
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import Trajectory
from trajga_ros.planning import PlanResult
from trajga_ros.ros.execution.execution import Braking, ExecutionFollower
from trajga_ros.ros.execution.replan_stop import locate_time, ON_PATH, STOP_LATENCY
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.requests.progress import PROGRESS_PERIOD
from trajga_ros.ros.requests.typed_messages import execution_feedback

#: Seconds between two feedback messages while executing (as the GA's progress: 5 Hz).
FEEDBACK_PERIOD = PROGRESS_PERIOD


def lever_lengths(robot: Any, q: Any) -> np.ndarray:
    """
    Return per-joint lengths (m) whose suffix sums bound how far a point of the arm moves per rad.

    :class:`~trajga_ros.control.replan_curve.ControllerCurve` weighs joint ``i``'s deviation by
    the sum of the lengths from ``i`` on; the arm's reach at ``q`` (its farthest covering
    sphere from the base, plus its radius) bounds every joint's lever, so it is put last.
    """
    centers, radii, _ = robot.covering(np.asarray(q, float))
    lengths = np.zeros(robot.dof)
    lengths[-1] = float(np.max(np.linalg.norm(centers, axis=-1) + radii)) if len(radii) else 1.0
    return lengths


def state_cruise(node: Any, stamp: Any) -> float:
    """
    Return how long (s) a stop from a joint state of ``stamp`` goes on before it brakes.

    The state's age by ``node``'s clock (when below 1 s: a stamp from another clock counts
    0) plus :data:`~trajga_ros.ros.execution.replan_stop.STOP_LATENCY`.
    """
    age = (node.get_clock().now().nanoseconds - conversions.nanoseconds_from_time(stamp)) * 1e-9
    return STOP_LATENCY + (age if 0.0 <= age < 1.0 else 0.0)


def chain_stop(call: Any, trajectory: Trajectory, q: np.ndarray, qd: np.ndarray | None,
               cruise: float, obstacles: Any = None) -> tuple[Trajectory, bool, bool]:
    """
    Plan a chain's stop from ``q`` (moving at ``qd``): along its trajectory when on it.

    As the two-link arm's (:func:`~trajga_ros.ros.execution.replan_stop.plan_stop`): on the
    path (within :data:`~trajga_ros.ros.execution.replan_stop.ON_PATH` rad) it brakes along it
    from where the arm is, else along its own velocity, after ``cruise`` s (the state's age
    and the way to the controller). Certified with the robot's own certificate against
    ``obstacles`` (default: the request's).

    :return: the stop (rad, s), whether it follows the path, whether it is certified clear.
    """
    problem = call.problem
    amax = problem.max_acceleration
    curve = ControllerCurve.build(trajectory, lever_lengths(problem.robot, q))
    index, error = locate(curve, q)
    along = len(curve) > 1 and error <= ON_PATH
    if along:
        tau = locate_time(curve, q, index)
        stop = braking_along(curve, tau, amax, path_rate(curve.sample(tau)[1], qd),
                             cruise=cruise)
    else:
        stop = braking_straight(q, np.zeros_like(q) if qd is None else qd, amax, cruise=cruise)
    obstacles = problem.obstacles if obstacles is None else obstacles
    safe = bool(np.all(problem.robot.certify(np.vstack([q, stop.q]), obstacles,
                                             problem.clearance)))
    return stop, along, safe


def chain_halt(interface: Any, run: Any, call: Any, follower: ExecutionFollower,
               trajectory: Trajectory) -> str:
    """
    Stop a chain arm: its goal was canceled or preempted while EXECUTING (:func:`chain_stop`).

    Sent only when the following was stopped by the goal's own interruption and nothing else
    was sent to the arm since (as :func:`~trajga_ros.ros.execution.replan_stop.halt`); stamped
    with the joint state's time, so the controller takes it up where the arm is.

    :param interface: the typed interface (``node``, ``path``, ``command``).
    :param trajectory: the executing trajectory (rad, s).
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
        stop, along, safe = chain_stop(call, trajectory, q, qd,
                                       state_cruise(interface.node, msg.header.stamp))
        out = conversions.trajectory_to_msg(stop, call.joint_names, call.settings.frame_id)
        if conversions.nanoseconds_from_time(msg.header.stamp) > 0:
            out.header.stamp = msg.header.stamp
        executions.finish(follower)
        interface.command.publish(out)
        executions.sent(call.number, 'stop', None, Braking(stop, time.monotonic()))
        how = 'along its path' if along else 'along its own velocity (it was off its path)'
        interface.node.get_logger().warning(
            f'request {call.number}: {run.interruption[1]}: the arm is stopped {how}, at rest '
            f'in {stop.duration:.2f} s' + ('' if safe else '; the stop is NOT certified clear '
                                                            'of the obstacles'))
        return (f': the arm was stopped {how} within the acceleration limits (at rest in '
                f'{stop.duration:.2f} s)')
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
                note = chain_halt(interface, run, call, follower, result.trajectory)
                break
            if verdict.state is not Execution.RUNNING:
                break
            run.goal_handle.publish_feedback(execution_feedback(
                result, call.config.generations, verdict.progress, run.elapsed))
    finally:
        run.settled()
        interface.path.executions.finish(follower)
    return word(call, result, follower, verdict, heard, note)
