"""
One planning job of the worker thread: what it plans, its cancel flag, its result.

A caller submits a request (anything with a ``problem`` and a ``config``, such as
:class:`PlanRequest` or the planner node's :class:`~trajga_ros.ros.requests.request.Request`) and
gets a
:class:`PlanJob` back. The job carries the cancel flag the GA polls between generations, the
event its callers wait on, and the hand-over between a caller that gives up (abandons it) and the
worker delivering its result. :func:`reconcile` words the result of a cancelled plan by why it
was cancelled. No ROS here: unit-tested without a graph.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import enum
import threading
from typing import Any, Protocol

import numpy as np
from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import GAConfig
from trajga_ros.planning import PlanningProblem, PlanResult


class CancelReason(enum.Enum):
    """Why a job was cancelled before its plan ended on its own."""

    PREEMPTED = 'preempted by a newer request'
    TIMEOUT = 'stopped by the max_planning_time watchdog'
    SHUTDOWN = 'the planner is shutting down'
    CANCELED = 'canceled by the client'


class Plannable(Protocol):
    """What the worker needs of a request: the problem and the GA settings."""

    @property
    def problem(self) -> PlanningProblem:
        """The planning problem."""

    @property
    def config(self) -> GAConfig:
        """The GA settings; ``max_planning_time`` is the job's budget."""


@dataclass
class PlanRequest:
    """
    The plainest request: a problem, GA settings and whatever the caller wants back.

    :ivar problem: the planning problem.
    :ivar config: the GA settings (``max_planning_time`` is the budget).
    :ivar tag: anything the caller wants back with the result.
    """

    problem: PlanningProblem
    config: GAConfig
    tag: Any = None


class PlanJob:
    """
    One planning request and, once done, its result.

    :param request: what to plan.
    :param number: the request's number, for the log.
    """

    def __init__(self, request: Plannable, number: int) -> None:
        self.request = request
        self.number = number
        self.result: PlanResult | None = None
        self.started_at: float | None = None
        self._lock = threading.Lock()
        self._done = threading.Event()
        self._cancel: CancelReason | None = None
        self._abandoned = False
        self._claimed = False

    @property
    def cancel_reason(self) -> CancelReason | None:
        """Why the job was cancelled, or None."""
        return self._cancel

    @property
    def abandoned(self) -> bool:
        """True when its caller stopped waiting: the result must not be acted upon."""
        return self._abandoned

    @property
    def done(self) -> bool:
        """True once the result is set."""
        return self._done.is_set()

    def cancel(self, reason: CancelReason) -> None:
        """Ask the plan to stop at the next generation; the first reason given is kept."""
        with self._lock:
            if self._cancel is None:
                self._cancel = reason

    def should_stop(self) -> bool:
        """Tell the GA to stop (polled once per generation)."""
        return self._cancel is not None

    def wait(self, timeout: float | None = None) -> PlanResult | None:
        """
        Wait for the result.

        :param timeout: seconds to wait at most (None: no limit).
        :return: the result, or None if it is not there yet.
        """
        self._done.wait(timeout)
        return self.result if self._done.is_set() else None

    def abandon(self) -> bool:
        """
        Give up waiting: the result, when it comes, is not to be delivered.

        :return: False when it is too late: the worker is already delivering the result, which
            :meth:`wait` will return shortly.
        """
        with self._lock:
            self._abandoned = not self._claimed
            return self._abandoned

    def wait_or_abandon(self, grace: float) -> PlanResult:
        """
        Wait for the result up to the budget plus ``grace`` (s); then cancel and abandon it.

        :return: the result, or, once the job is abandoned (its late result is never
            delivered), TIMED_OUT saying so.
        """
        budget = self.request.config.max_planning_time + grace
        result = self.wait(budget)
        if result is not None:
            return result
        self.cancel(CancelReason.TIMEOUT)
        if not self.abandon():
            return self.wait()
        return PlanResult(Outcome.TIMED_OUT,
                          f'no answer from the planning thread within {budget:g} s '
                          f'(max_planning_time + {grace:g} s); its late result will be '
                          f'discarded', seed=self.request.config.seed)

    def claim(self) -> bool:
        """Mark the result as being delivered, unless the caller gave up already."""
        with self._lock:
            self._claimed = not self._abandoned
            return self._claimed

    def finish(self, result: PlanResult) -> None:
        """Set the result and wake the waiters (the worker calls this, once)."""
        self.result = result
        self._done.set()


def without_path(result: PlanResult, outcome: Outcome, reason: str) -> PlanResult:
    """Return a copy of a result as a failure: no path, no trajectory."""
    return dataclasses.replace(result, outcome=outcome, reason=reason, note='',
                               cost=float('inf'), joint_path=np.zeros((0, 2)),
                               ee_path=np.zeros((0, 2)), trajectory=None)


def reconcile(job: PlanJob, result: PlanResult) -> PlanResult:
    """
    Word the result of a cancelled plan by why it was cancelled.

    Preempted (by a newer request or a shutdown): PREEMPTED, even when the GA had found a
    path, since a newer request supersedes it. Canceled by its client: CANCELED, likewise.
    Stopped by the watchdog: a feasible best path is
    a success that says so in its note; no feasible path is TIMED_OUT. Any other outcome (a
    search that ended on its own, an internal error) is kept as it is.
    """
    reason = job.cancel_reason
    if reason is None or result.outcome not in (Outcome.SUCCEEDED, Outcome.PREEMPTED):
        return result
    done = 'before it started' if result.generations == 0 \
        else f'after {result.generations} generations, {result.plan_time_s:.3f} s'
    if reason is CancelReason.TIMEOUT:
        budget = job.request.config.max_planning_time
        if result.outcome is Outcome.SUCCEEDED:
            return dataclasses.replace(result, note=(
                f'{reason.value} ({budget:g} s) {done}; this is the best collision-free path '
                f'found so far'))
        return without_path(result, Outcome.TIMED_OUT,
                            f'no collision-free path within max_planning_time {budget:g} s '
                            f'({reason.value} {done})')
    outcome = Outcome.CANCELED if reason is CancelReason.CANCELED else Outcome.PREEMPTED
    return without_path(result, outcome, f'{reason.value} {done}')


def internal_error(exc: BaseException, what: str = 'the planner raised',
                   seed: int | None = None) -> PlanResult:
    """
    Report an exception as the outcome INTERNAL_ERROR, its text in the reason.

    :param exc: the exception caught.
    :param what: what failed, e.g. ``the planner raised``.
    :param seed: the GA seed of the request, when known.
    :return: a result without a path, whose reason reads e.g. ``the planner raised
        RuntimeError: boom (a bug: the traceback is in the log)``.
    """
    text = ' '.join(str(exc).split())
    return PlanResult(Outcome.INTERNAL_ERROR,
                      f'{what} {type(exc).__name__}' + (f': {text}' if text else '')
                      + ' (a bug: the traceback is in the log)', seed=seed)
