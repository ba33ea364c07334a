"""
Following the execution of a sent trajectory, from ``joint_states``, until it ends.

An :class:`ExecutionFollower` feeds every joint state the planner receives (in its
subscription's thread) to an :class:`~trajga_ros.ros.execution_monitor.ExecutionMonitor` and
wakes its waiter when the monitor's verdict is final: the arm arrived (the last point within
``goal_tolerance``, at rest) or failed (did not start within ``execution_start_timeout``, did not
arrive within the trajectory's duration plus ``execution_time_margin``). Its waiter (the
action's goal, in an executor thread, never the planning thread) waits on an event, with a
timeout that is the feedback period: on every wake-up it checks the deadlines (the monitor's
``tick``, so a silent arm fails too) and publishes the progress. A follower is stopped early
by a cancel, a newer goal, another trajectory sent to the arm or a shutdown.

:class:`Executions` holds the one execution being followed: the arm executes the last
trajectory sent to it, so sending another ends the following of the previous one (PREEMPTED).
A replanning goal also *watches* (:meth:`Executions.watch`): its listener hears of every
obstacles message and joint state as they arrive (their receive times), after they are stored.
No rclpy here: unit-tested without a graph.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
import threading
import time
from typing import Any

from numpy.typing import ArrayLike
from sensor_msgs.msg import JointState
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import Trajectory
from trajga_ros.ros import conversions
from trajga_ros.ros.execution_monitor import (
    Execution,
    ExecutionLimits,
    ExecutionMonitor,
    Verdict,
)


def execution_limits(settings: Any) -> ExecutionLimits:
    """Return the limits of an execution from the planner's settings (rad, s)."""
    return ExecutionLimits(goal_tolerance=settings.goal_tolerance,
                           start_timeout=settings.execution_start_timeout,
                           arrival_margin=settings.execution_time_margin,
                           max_tracking_error=settings.max_tracking_error)


class ExecutionFollower:
    """
    Follow one trajectory sent to the arm.

    :param number: the number of the request that sent it.
    :param trajectory: the trajectory sent, in the planner's joint convention (rad, s).
    :param sent_at: when it was sent (s, ``clock``).
    :param limits: the tolerances and time limits of the execution.
    :param joint_names: the joints, in the trajectory's order.
    :param signs: +1 or -1 per joint: planner angle = sign * joint_states position.
    :param start_offset: how far (rad) the trajectory started from the arm's last state, for
        the reason of a failure.
    :param clock: the monotonic clock (s) of ``sent_at`` and of the joint states' receipt.
    """

    def __init__(self, number: int, trajectory: Trajectory, sent_at: float,
                 limits: ExecutionLimits, joint_names: Sequence[str],
                 signs: ArrayLike = (1, 1), start_offset: float = 0.0,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.number = number
        self.start_offset = start_offset
        self._monitor = ExecutionMonitor(trajectory.t, trajectory.q, sent_at, limits)
        self._names = tuple(joint_names)
        self._signs = signs
        self._clock = clock
        self._lock = threading.Lock()
        self._ended = threading.Event()
        self._stopped: tuple[Outcome, str] | None = None

    @property
    def stopped(self) -> tuple[Outcome, str] | None:
        """Why the following was stopped before the verdict was final (outcome, reason)."""
        return self._stopped

    def on_joint_state(self, msg: JointState, received: float) -> None:
        """
        Take a joint state received at ``received`` (s, ``clock``).

        One without our joints, or with bad values, only advances the clock.
        """
        try:
            q, qd = conversions.joint_state_positions(msg, self._names, self._signs)
        except ValueError:
            q = qd = None
        with self._lock:
            if q is None:
                verdict = self._monitor.tick(received)
            else:
                verdict = self._monitor.update(received, q, qd)
        if verdict.state is not Execution.RUNNING:
            self._ended.set()

    def stop(self, outcome: Outcome, reason: str) -> None:
        """Stop following (the first reason given is kept) and wake the waiter."""
        with self._lock:
            if self._stopped is None and self._monitor.verdict.state is Execution.RUNNING:
                self._stopped = (outcome, reason)
        self._ended.set()

    def wait(self, timeout: float) -> Verdict:
        """
        Wait up to ``timeout`` (s) for the end, then check the deadlines.

        :return: the monitor's verdict now (RUNNING also when the following was stopped: see
            :attr:`stopped`).
        """
        self._ended.wait(timeout)
        with self._lock:
            verdict = self._monitor.tick(self._clock())
        if verdict.state is not Execution.RUNNING:
            self._ended.set()
        return verdict

    @property
    def ended(self) -> bool:
        """True once the verdict is final or the following was stopped."""
        return self._ended.is_set()


class Executions:
    """The execution being followed, at most one; thread-safe."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._current: ExecutionFollower | None = None
        self._listener: Any = None

    def watch(self, listener: Any) -> None:
        """
        Tell ``listener`` of every obstacles message and joint state from now on.

        :param listener: has ``on_obstacles(received)`` and ``on_joint_state(received)``
            (receive times, s, monotonic); quick, they run in the subscriptions' thread. One
            listener at a time: a newer one replaces it.
        """
        self._listener = listener

    def unwatch(self, listener: Any) -> None:
        """Stop telling ``listener`` (if it is still the one watching)."""
        with self._lock:
            if self._listener is listener:
                self._listener = None

    def on_obstacles(self, msg: Any, received: float) -> None:
        """Tell the listener that an obstacles message was received (and stored)."""
        listener = self._listener
        if listener is not None:
            listener.on_obstacles(received)

    @property
    def current(self) -> ExecutionFollower | None:
        """The execution being followed, or None."""
        return self._current

    def sent(self, number: int, source: str,
             follower: ExecutionFollower | None = None) -> None:
        """
        Note that request ``number`` sent a trajectory: the previous one is no longer followed.

        :param follower: the new trajectory's follower, when its execution is followed.
        """
        with self._lock:
            previous, self._current = self._current, follower
        if previous is not None and previous is not follower:
            previous.stop(Outcome.PREEMPTED,
                          f'request {number} ({source}) sent a new trajectory to the arm')

    def on_joint_state(self, msg: JointState, received: float) -> None:
        """Feed a joint state to the execution being followed, if any."""
        follower = self._current
        if follower is not None:
            follower.on_joint_state(msg, received)
        listener = self._listener
        if listener is not None:
            listener.on_joint_state(received)

    def finish(self, follower: ExecutionFollower) -> None:
        """Forget ``follower`` once its waiter is done with it."""
        with self._lock:
            if self._current is follower:
                self._current = None

    def stop_all(self, reason: str) -> None:
        """Stop following (PREEMPTED, ``reason``), e.g. when the node shuts down."""
        with self._lock:
            follower, self._current = self._current, None
        if follower is not None:
            follower.stop(Outcome.PREEMPTED, reason)
