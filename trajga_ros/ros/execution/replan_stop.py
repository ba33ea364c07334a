"""
Deciding a stop while a trajectory executes: what the arm does now, and whether it is safe.

:class:`ReplanListener` is what a replanning goal hears from the subscriptions (through
:meth:`~trajga_ros.ros.execution.execution.Executions.watch`): an obstacles message was received
(only the latest matters: a storm of messages is coalesced into one check at a time) or a joint
state was. :func:`plan_stop` turns the arm's state and the executing curve into a stop
trajectory (along the path when the arm is on it, else along its velocity) and checks the stop
against the scene: the configuration now and every interval of the stop. :class:`ReplanEvent`
records one stop, for the log, the result's reason and the benchmark. :func:`follow_to_rest`
waits, in a goal's thread, for the arm to rest at a stop's end. :func:`stop_message` plans the
stop from the arm's latest state and stamps it with that state's time; :func:`halt` sends one
when a goal is canceled or preempted while EXECUTING (with or without ``replan``), so the arm
comes to rest on the path it was executing. No rclpy here (the node and its publisher are
passed in).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
import threading
import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike
from trajga_ros.control.execution_monitor import Execution
from trajga_ros.control.replan_brake import braking_along, braking_straight, path_rate
from trajga_ros.control.replan_curve import check_polyline, ControllerCurve, FloatArray, locate
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import Trajectory
from trajga_ros.robot.two_link.collision import in_collision, Scene
from trajga_ros.ros.execution.execution import Braking, ExecutionFollower, Executions
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.requests.progress import PROGRESS_PERIOD
from trajga_ros.ros.requests.request import joint_state_or_none

#: Farther (rad) from the curve than this, the arm is stopped along its own velocity.
ON_PATH = 0.01
#: Seconds a stop may take to reach the controller, beyond the age of the state it starts from:
#: the arm goes on along its path that long before the stop brakes. Whenever the stop arrives
#: within it, the controller takes it up exactly where the arm is (a few cm of extra travel at
#: most, and the stop is checked with them); one arriving later would find the arm ahead of it.
STOP_LATENCY = 0.05


class ReplanListener:
    """News for a replanning goal's thread: wake it, and say what arrived (thread-safe)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._event = threading.Event()
        self._obstacles: float | None = None

    def on_obstacles(self, received: float) -> None:
        """Note an obstacles message received at ``received`` (s, monotonic): the latest wins."""
        with self._lock:
            self._obstacles = received
        self._event.set()

    def on_joint_state(self, received: float) -> None:
        """Note a joint state received: wake the waiter (the execution may have ended)."""
        self._event.set()

    def wake(self) -> None:
        """Wake the waiter (the goal was canceled or preempted)."""
        self._event.set()

    def force(self, received: float) -> None:
        """Ask for a check of the obstacles now (a new trajectory was sent)."""
        self.on_obstacles(received)

    def wait(self, timeout: float) -> float | None:
        """
        Wait up to ``timeout`` (s) for news.

        :return: the receive time of the latest obstacles message not yet taken, or None.
        """
        self._event.wait(timeout)
        with self._lock:
            self._event.clear()
            received, self._obstacles = self._obstacles, None
        return received


@dataclass
class ReplanEvent:
    """
    One stop of a replanning goal.

    :ivar kind: ``obstacles`` (the rest of the path became blocked) or ``deviation`` (the arm
        left its path).
    :ivar received: when the obstacles message was received (s, monotonic), or the deviation
        seen.
    :ivar published: when the stop was published (s, monotonic).
    :ivar stop: where the stop ends (rad).
    :ivar duration: s the stop lasts.
    :ivar safe: the stop keeps the clearance (the arm is clear now, the stop certified).
    :ivar along: the stop follows the path (else the arm's velocity: it was off its path).
    :ivar rest_at: when the arm was seen at rest at the stop's end (s, monotonic).
    :ivar replan_time_s: s the replan from rest took (the planner's own time), once done.
    :ivar replan_timing_s: s of the new plan's time parameterisation (outside
        ``replan_time_s``, as in every plan's figures).
    :ivar resent_at: when the new trajectory was published (s, monotonic), once done.
    :ivar outcome: the replan's outcome name, once done.
    """

    kind: str
    received: float
    published: float = 0.0
    stop: FloatArray = field(default_factory=lambda: np.zeros(2))
    duration: float = 0.0
    safe: bool = True
    along: bool = True
    rest_at: float | None = None
    replan_time_s: float | None = None
    replan_timing_s: float | None = None
    resent_at: float | None = None
    outcome: str = ''

    @property
    def reaction_s(self) -> float:
        """Seconds from the message received (or the deviation seen) to the stop published."""
        return self.published - self.received

    @property
    def replan_wall_s(self) -> float | None:
        """Seconds from the arm at rest to the new trajectory published (None: not sent)."""
        if self.rest_at is None or self.resent_at is None:
            return None
        return self.resent_at - self.rest_at


def locate_time(curve: ControllerCurve, q: ArrayLike, index: int) -> float:
    """Return the trajectory time (s) of ``q`` projected on the polyline near sample ``index``."""
    q = np.asarray(q, float)
    best, when = np.inf, float(curve.t[index])
    for a in (index - 1, index):
        if a < 0 or a + 1 >= len(curve):
            continue
        ab = curve.q[a + 1] - curve.q[a]
        u = float(np.clip((q - curve.q[a]) @ ab / max(float(ab @ ab), 1e-300), 0.0, 1.0))
        gap = float(np.linalg.norm(curve.q[a] + u * ab - q))
        if gap < best:
            best, when = gap, float(curve.t[a] + u * (curve.t[a + 1] - curve.t[a]))
    return when


@dataclass(frozen=True)
class Stop:
    """
    A stop planned from the arm's state.

    :ivar trajectory: the stop, from the arm's state (t = 0) to rest.
    :ivar along: True when it follows the executing path.
    :ivar touching: the arm is within the clearance of an obstacle now.
    :ivar safe: the arm is clear now and every interval of the stop is certified.
    """

    trajectory: Trajectory
    along: bool
    touching: bool
    safe: bool


def plan_stop(curve: ControllerCurve | None, index: int, tracking_error: float, q: ArrayLike,
              qd: ArrayLike | None, max_acceleration: ArrayLike, scene: Scene,
              cruise: float = 0.0) -> Stop:
    """
    Plan the stop of the arm at ``q`` (moving at ``qd``) and check it against ``scene``.

    On the path (``tracking_error <= ON_PATH``): along it, from where the arm is
    (:func:`locate_time`) at its rate along it, going on for ``cruise`` s first (the age of
    the state, plus the way to the controller); off it: along the arm's velocity, likewise
    after ``cruise`` s.
    """
    q = np.asarray(q, float)
    along = curve is not None and len(curve) > 1 and tracking_error <= ON_PATH
    if along:
        tau = locate_time(curve, q, index)
        _, tangent, _ = curve.sample(tau)
        trajectory = braking_along(curve, tau, max_acceleration, path_rate(tangent, qd),
                                   cruise=cruise)
    else:
        velocity = np.zeros_like(q) if qd is None else np.asarray(qd, float)
        trajectory = braking_straight(q, velocity, max_acceleration, cruise=cruise)
    lengths = curve.link_lengths if curve is not None else np.ones(len(q))
    margin = curve.margin if curve is not None else 0.0
    touching = bool(len(scene.obstacles)) and bool(in_collision(q, lengths, scene))
    certified = check_polyline(np.vstack([q, trajectory.q]), lengths, scene, margin)
    return Stop(trajectory, along, touching, bool(certified.all()) and not touching)


def follow_to_rest(run: Any, executions: Executions, follower: ExecutionFollower,
                   feedback: Callable[[], None]) -> tuple[bool, Any]:
    """
    Follow a stop until the arm rests at its end; ``feedback()`` on every wake-up (5 Hz).

    :param run: the goal (a cancel request or an interruption ends the wait).
    :param follower: the stop's follower, fed by ``executions`` (forgotten there at the end).
    :return: ``(True, '')`` at rest; ``(False, (outcome, reason))`` when the goal was canceled
        or preempted; ``(False, reason)`` when the arm did not come to rest there.
    """
    run.follower = follower
    if run.interruption is not None:
        follower.stop(*run.interruption)
    try:
        while True:
            if run.goal_handle.is_cancel_requested:
                run.interrupt(Outcome.CANCELED, 'canceled by the client')
            verdict = follower.wait(PROGRESS_PERIOD)
            if follower.stopped is not None:
                return False, follower.stopped
            if verdict.state is Execution.ARRIVED:
                return True, ''
            if verdict.state is Execution.FAILED:
                return False, verdict.reason
            feedback()
    finally:
        executions.finish(follower)


def arm_state(inputs: Any, settings: Any) -> tuple[np.ndarray, np.ndarray | None, Any] | None:
    """
    Return the arm's latest state: positions (rad), velocities (rad/s), its stamp; or None.

    :param inputs: the node's latest inputs (``snapshot().joint_state``); planner signs.
    """
    msg = inputs.snapshot().joint_state
    state = joint_state_or_none(msg, settings)
    return None if state is None else (*state, msg.header.stamp)


def track(inputs: Any, settings: Any, curve: ControllerCurve, index: int) -> int:
    """Return the curve's sample where the arm is now, from ``index`` on (``index``: unknown)."""
    state = arm_state(inputs, settings)
    return index if state is None else locate(curve, state[0], index)[0]


def stop_message(node: Any, settings: Any, curve: ControllerCurve, index: int, state: Any,
                 scene: Scene) -> tuple[Stop, Any]:
    """
    Plan the stop of the arm's ``state`` (:func:`arm_state`) on ``curve`` and its message.

    The arm is located on the curve from sample ``index`` on (where it was last found).

    The message (arm's joint convention) is stamped with the state's time: the controller takes
    it up where the arm is. The stop goes on along the path for the state's age (by ``node``'s
    clock) plus :data:`STOP_LATENCY` before it brakes.

    :return: the stop (:func:`plan_stop`) and its ``JointTrajectory``.
    """
    q, qd, stamp = state
    index, error = locate(curve, q, index)
    stamped = conversions.nanoseconds_from_time(stamp)
    age = (node.get_clock().now().nanoseconds - stamped) * 1e-9
    cruise = STOP_LATENCY + (age if 0.0 <= age < 1.0 else 0.0)
    stop = plan_stop(curve, index, error, q, qd, settings.max_acceleration, scene, cruise)
    msg = conversions.trajectory_to_msg(stop.trajectory, settings.joint_names,
                                        settings.frame_id, settings.joint_signs)
    if stamped > 0:
        msg.header.stamp = stamp  # it starts where the arm was at this state's time
    return stop, msg


def halt(interface: Any, run: Any, call: Any, curve: ControllerCurve, index: int,
         follower: ExecutionFollower, scene: Scene) -> str:
    """
    Stop the arm along its path: the goal was canceled or preempted while EXECUTING.

    Sent only when the following was stopped by the goal's own interruption (``run``) and
    nothing else was sent to the arm since: a trajectory another request sends replaces the
    playing one, as before. The stop is :func:`stop_message`'s, within the acceleration
    limits; it is the arm's last command from this goal, and :attr:`Executions.braking` tells
    a goal that starts from the arm's state where it ends. The goal is settled in any case.

    :param interface: the typed interface (``node``, ``path``, ``command``).
    :param curve: the executing trajectory's curve; ``index``: where the arm was last found.
    :param scene: the obstacles the stop is checked against (the log says when it is not clear).
    :return: what the goal's reason adds ('' when no stop was sent).
    """
    try:
        executions, settings = interface.path.executions, call.settings
        if run.interruption is None or follower.stopped != run.interruption \
                or executions.current is not follower:
            return ''
        state = arm_state(interface.path.inputs, settings)
        if state is None:
            return (': the arm could not be stopped (no joint state to stop it from): it goes on '
                    'to the last point of the trajectory')
        stop, msg = stop_message(interface.node, settings, curve, index, state, scene)
        executions.finish(follower)
        interface.command.publish(msg)
        executions.sent(call.number, 'stop', None, Braking(stop.trajectory, time.monotonic()))
        how = 'along its path' if stop.along else 'along its own velocity (it was off its path)'
        interface.node.get_logger().warning(
            f'request {call.number}: {run.interruption[1]}: the arm is stopped {how}, at rest '
            f'in {stop.trajectory.duration:.2f} s at '
            f'{np.degrees(stop.trajectory.q[-1]).round(2).tolist()} deg'
            + ('' if stop.safe else '; the stop is NOT certified clear of the obstacles'))
        after = '; nothing more is sent' if run.interruption[0] is Outcome.CANCELED else ''
        return (f': the arm was stopped {how} within the acceleration limits (at rest in '
                f'{stop.trajectory.duration:.2f} s{after})')
    finally:
        run.settled()
