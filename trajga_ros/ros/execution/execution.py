"""
Following the execution of a sent trajectory, from ``joint_states``, until it ends.

An :class:`ExecutionFollower` feeds every joint state the planner receives (in its
subscription's thread) to an :class:`~trajga_ros.control.execution_monitor.ExecutionMonitor` and
wakes its waiter when the monitor's verdict is final: the arm arrived (the last point within
``goal_tolerance``, at rest) or failed (did not start within ``execution_start_timeout``, did not
arrive within the trajectory's duration plus ``execution_time_margin``). Its waiter (the
action's goal, in an executor thread, never the planning thread) waits on an event, with a
timeout that is the feedback period: on every wake-up it checks the deadlines (the monitor's
``tick``, so a silent arm fails too) and publishes the progress. A follower is stopped early
by a cancel, a newer goal, another trajectory sent to the arm or a shutdown.

:class:`Executions` holds the one execution being followed: the arm executes the last
trajectory sent to it, so sending another ends the following of the previous one (PREEMPTED).
:class:`GoalRun` is one goal of the action: its job, its following, its interruption.
A replanning goal also *watches* (:meth:`Executions.watch`): its listener hears of every
obstacles message and joint state as they arrive (their receive times), after they are stored.
While a stop is played (a replanning stop, or the stop of a goal canceled or preempted while
it executed), :attr:`Executions.braking` says where the arm comes to rest: a goal that starts
from the arm's state then plans from there, and sends once the arm rests. A goal that follows
the plan it sent is :attr:`GoalRun.moving`: its thread stops the arm on a cancel or a newer
goal, and :meth:`GoalRun.preempt` waits until that stop is sent. No rclpy here: unit-tested
without a graph.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
import threading
import time
from typing import Any, TYPE_CHECKING

from numpy.typing import ArrayLike
from sensor_msgs.msg import JointState
from trajga_ros.control.execution_monitor import (
    Execution,
    ExecutionLimits,
    ExecutionMonitor,
    Verdict,
)
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import Trajectory
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.requests.job import CancelReason, PlanJob

if TYPE_CHECKING:
    from trajga_ros.ros.requests.request import Request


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


@dataclass(frozen=True)
class Braking:
    """
    A stop sent to the moving arm: its trajectory (planner's convention, rad, s) and when.

    :ivar trajectory: the stop, ending at rest at ``trajectory.q[-1]``.
    :ivar published: when it was published (s, monotonic).
    :ivar margin: s after its end during which the arm still counts as stopping there.
    """

    trajectory: Trajectory
    published: float
    margin: float = 1.0

    @property
    def rest(self) -> Any:
        """Where the arm comes to rest (rad)."""
        return self.trajectory.q[-1].copy()

    def playing(self, now: float) -> bool:
        """Return True until ``margin`` s after the stop's end (``now``: s, monotonic)."""
        return now <= self.published + self.trajectory.duration + self.margin


class Executions:
    """The execution being followed, at most one; thread-safe."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._current: ExecutionFollower | None = None
        self._listener: Any = None
        self._braking: Braking | None = None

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

    @property
    def braking(self) -> Braking | None:
        """The stop the arm is playing (the last trajectory sent), or None."""
        braking = self._braking
        return braking if braking is not None and braking.playing(time.monotonic()) else None

    def sent(self, number: int, source: str, follower: ExecutionFollower | None = None,
             braking: Braking | None = None) -> None:
        """
        Note that request ``number`` sent a trajectory: the previous one is no longer followed.

        :param follower: the new trajectory's follower, when its execution is followed.
        :param braking: the trajectory is a stop (or the arm still plays one): where it rests.
        """
        with self._lock:
            previous, self._current = self._current, follower
            self._braking = braking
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


class GoalRun:
    """
    One goal of the action: its job, then its execution, and why it was interrupted.

    :param goal_handle: the goal.
    """

    def __init__(self, goal_handle: Any) -> None:
        self.goal_handle = goal_handle
        self.accepted_at = time.monotonic()
        self.call: Request | None = None
        self.follower: ExecutionFollower | None = None
        self.braking: Any = None  # the stop whose end is the plan's start, if any
        self.replans = 0
        self._job: PlanJob | None = None
        self._lock = threading.Lock()
        self.interruption: tuple[Outcome, str] | None = None
        #: True while the goal follows a plan it sent (EXECUTING); see :meth:`settled`.
        self.moving = False
        #: Set while the goal is not moving: the stop of its interruption, if any, was sent.
        self.halted = threading.Event()
        self.halted.set()
        #: Wakes the goal's thread at once on an interruption (a replanning goal's), or None.
        self.wake: Callable[[], None] | None = None

    @property
    def elapsed(self) -> float:
        """Seconds since the goal was accepted."""
        return time.monotonic() - self.accepted_at

    def attach(self, job: PlanJob) -> None:
        """Note the goal's planning job (interrupted at once if the goal already was)."""
        with self._lock:
            self._job = job
        if self.interruption is not None:
            self.interrupt(*self.interruption)

    def interrupt(self, outcome: Outcome, reason: str) -> None:
        """Cancel (CANCELED) or preempt (PREEMPTED) the goal: its plan, or its following."""
        with self._lock:
            if self.interruption is None:
                self.interruption = (outcome, reason)
            outcome, reason = self.interruption
            job, call = self._job, self.call
        if job is not None:
            job.cancel(CancelReason.CANCELED if outcome is Outcome.CANCELED
                       else CancelReason.PREEMPTED)
        follower = self.follower or (call.follower if call is not None else None)
        if follower is not None:
            follower.stop(outcome, reason)
        if self.wake is not None:
            self.wake()

    def preempt(self, reason: str, timeout: float) -> None:
        """
        Preempt the goal (PREEMPTED) and wait up to ``timeout`` s for its arm's stop to be sent.

        A goal that follows its plan (:attr:`moving`) publishes a stop along its path from its
        own thread; a newer goal that starts from the arm's state waits for it, then plans
        from where it ends (:attr:`Executions.braking`).
        """
        self.interrupt(Outcome.PREEMPTED, reason)
        if self.moving:
            self.halted.wait(timeout)

    def settled(self) -> None:
        """Note that the goal no longer follows its plan (stopped, arrived, failed, replanning)."""
        self.moving = False
        self.halted.set()

    def send(self, send: Callable[[], ExecutionFollower | None]) -> ExecutionFollower | None:
        """Run ``send`` unless the goal was interrupted (atomically); return its follower."""
        with self._lock:
            if self.interruption is not None:
                return None
            self.follower = send()
            if self.follower is not None:
                self.halted.clear()
                self.moving = True
            return self.follower
