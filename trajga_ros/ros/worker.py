"""
The planner node's one worker thread: it runs one plan at a time, newest request first.

A request is a :class:`PlanJob`. Submitting a job preempts the plan that is running (its cancel
flag is set; the GA polls it between generations) and replaces a job still waiting to start
(finished at once as PREEMPTED). Whoever waits for a job gets a result in bounded time: a
caller that gives up abandons its job, whose late result is then never delivered. A job whose
plan runs past its budget is cancelled by :meth:`PlanWorker.enforce_deadline` (the node's
watchdog timer). While a job plans, its progress is reported at most every ``progress_period``
seconds (the GA calls back after every generation, hundreds of times a second: the throttle
keeps the reporting cheap). No ROS here, so the threading is unit-tested without a graph.
"""

from __future__ import annotations

from collections.abc import Callable
import dataclasses
from dataclasses import dataclass, field
import enum
import math
import threading
import time
import traceback
from typing import Any

import numpy as np
from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import GAConfig
from trajga_ros.planning import plan, PlanningProblem, PlanResult

#: ``plan_function(problem, config, should_stop=..., on_generation=...) -> PlanResult``, like
#: :func:`planner.plan`; ``on_generation`` is only passed by a worker given ``on_progress``.
PlanFunction = Callable[..., PlanResult]
#: Default period (s) of the progress reports: five a second.
PROGRESS_PERIOD = 0.2


class CancelReason(enum.Enum):
    """Why a job was cancelled before its plan ended on its own."""

    PREEMPTED = 'preempted by a newer request'
    TIMEOUT = 'stopped by the max_planning_time watchdog'
    SHUTDOWN = 'the planner is shutting down'


@dataclass
class PlanRequest:
    """
    What one job plans, and how it is named in the log.

    :ivar problem: the planning problem.
    :ivar config: the GA settings (``max_planning_time`` is the budget).
    :ivar info: anything the caller wants back with the result (the node keeps the inputs
        for its log line here).
    """

    problem: PlanningProblem
    config: GAConfig
    info: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Progress:
    """
    Where a running plan stands after a generation of the GA.

    :ivar generation: generations evaluated so far (from 1).
    :ivar best_cost: best feasible ``T`` so far (rad), inf while none is feasible.
    :ivar feasible: True once a feasible individual has been found.
    :ivar elapsed_s: seconds since the GA started.
    """

    generation: int
    best_cost: float
    feasible: bool
    elapsed_s: float


class ProgressThrottle:
    """
    Pass on at most one GA progress callback per period; the first one at once.

    :param report: receives the :class:`Progress` let through.
    :param period: seconds between two reports at least.
    :param clock: the monotonic clock (s), injectable for tests.
    """

    def __init__(self, report: Callable[[Progress], None], period: float = PROGRESS_PERIOD,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._report = report
        self._period = period
        self._clock = clock
        self._last = -math.inf

    def __call__(self, generation: int, best_cost: float, feasible: bool,
                 elapsed_s: float) -> None:
        """Report the generation, unless the last report is less than a period old."""
        now = self._clock()
        if now - self._last < self._period:
            return
        self._last = now
        self._report(Progress(generation, best_cost, feasible, elapsed_s))


class PlanJob:
    """
    One planning request and, once done, its result.

    :param request: what to plan.
    :param number: the request's number, for the log.
    """

    def __init__(self, request: PlanRequest, number: int) -> None:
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
            if self._claimed:
                return False
            self._abandoned = True
            return True

    def _claim(self) -> bool:
        """Mark the result as being delivered, unless the caller gave up already."""
        with self._lock:
            if self._abandoned:
                return False
            self._claimed = True
            return True

    def _finish(self, result: PlanResult) -> None:
        self.result = result
        self._done.set()


def _without_path(result: PlanResult, outcome: Outcome, reason: str) -> PlanResult:
    """Return a copy of a result as a failure: no path, no trajectory."""
    return dataclasses.replace(result, outcome=outcome, reason=reason, note='',
                               cost=float('inf'), joint_path=np.zeros((0, 2)),
                               ee_path=np.zeros((0, 2)), trajectory=None)


def reconcile(job: PlanJob, result: PlanResult) -> PlanResult:
    """
    Word the result of a cancelled plan by why it was cancelled.

    Preempted (by a newer request or a shutdown): PREEMPTED, even when the GA had found a
    path, since a newer request supersedes it. Stopped by the watchdog: a feasible best path is
    a success that says so in its note; no feasible path is TIMED_OUT.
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
        return _without_path(result, Outcome.TIMED_OUT,
                             f'no collision-free path within max_planning_time {budget:g} s '
                             f'({reason.value} {done})')
    return _without_path(result, Outcome.PREEMPTED, f'{reason.value} {done}')


class PlanWorker:
    """
    One owned thread that plans the newest request; start it, and stop it before destruction.

    :param on_finished: called with every finished job, in the thread that finished it (the
        worker, or a submitter for a job replaced before it started), before its waiters wake.
        It must check :attr:`PlanJob.abandoned` before acting on the result.
    :param plan_function: the planner (injectable for tests).
    :param log_error: receives a message when ``plan_function``, ``on_finished`` or
        ``on_progress`` raise.
    :param warm_up: run first in the thread, before any job (e.g. slow imports of the core).
    :param on_progress: called in the worker thread with the running job and its
        :class:`Progress`, at most every ``progress_period`` seconds and never after the job
        was cancelled; it must be quick, the GA waits for it. None: no ``on_generation`` is
        passed to ``plan_function``.
    :param progress_period: seconds between two progress reports at least.
    """

    def __init__(self, on_finished: Callable[[PlanJob], None] | None = None, *,
                 plan_function: PlanFunction = plan,
                 log_error: Callable[[str], None] | None = None,
                 warm_up: Callable[[], object] | None = None,
                 on_progress: Callable[[PlanJob, Progress], None] | None = None,
                 progress_period: float = PROGRESS_PERIOD) -> None:
        self._warm_up = warm_up
        self._on_finished = on_finished
        self._on_progress = on_progress
        self._progress_period = progress_period
        self._plan = plan_function
        self._log_error = log_error or (lambda message: None)
        self._condition = threading.Condition()
        self._pending: PlanJob | None = None
        self._running: PlanJob | None = None
        self._stopping = False
        self._count = 0
        self._thread = threading.Thread(target=self._loop, name='trajga_plan_worker',
                                        daemon=True)

    @property
    def running(self) -> PlanJob | None:
        """The job being planned, or None."""
        return self._running

    @property
    def alive(self) -> bool:
        """True while the thread runs."""
        return self._thread.is_alive()

    def next_number(self) -> int:
        """Return the number of a new request (also one answered without planning)."""
        with self._condition:
            self._count += 1
            return self._count

    def start(self) -> None:
        """Start the thread."""
        self._thread.start()

    def submit(self, request: PlanRequest, number: int | None = None) -> PlanJob:
        """
        Queue a request: it preempts the running plan and replaces a waiting one.

        :param number: the request's number (default: the next one).
        :return: its job; a stopped worker finishes it at once as PREEMPTED.
        """
        job = PlanJob(request, self.next_number() if number is None else number)
        with self._condition:
            replaced, self._pending = self._pending, job
            if self._running is not None:
                self._running.cancel(CancelReason.PREEMPTED)
            stopping = self._stopping
            self._condition.notify_all()
        if replaced is not None:
            replaced.cancel(CancelReason.PREEMPTED)
            self._complete(replaced,
                           PlanResult(Outcome.PREEMPTED, seed=replaced.request.config.seed))
        if stopping:
            self._take_pending(job)
        return job

    def enforce_deadline(self, grace: float = 0.0, now: float | None = None) -> PlanJob | None:
        """
        Cancel the running plan when it has run past its budget plus ``grace`` (s).

        :return: the job cancelled by this call, or None.
        """
        now = time.monotonic() if now is None else now
        with self._condition:
            job = self._running
        if job is None or job.started_at is None or job.cancel_reason is not None:
            return None
        if now - job.started_at <= job.request.config.max_planning_time + grace:
            return None
        job.cancel(CancelReason.TIMEOUT)
        return job

    def stop(self, timeout: float | None = None) -> bool:
        """
        Cancel every job (waiters get PREEMPTED) and join the thread.

        :param timeout: seconds to wait for the thread (None: no limit).
        :return: True when the thread has ended.
        """
        with self._condition:
            self._stopping = True
            pending, self._pending = self._pending, None
            if self._running is not None:
                self._running.cancel(CancelReason.SHUTDOWN)
            self._condition.notify_all()
        if pending is not None:
            self._take_pending(pending)
        if self._thread.is_alive():
            self._thread.join(timeout)
        return not self._thread.is_alive()

    def _take_pending(self, job: PlanJob) -> None:
        """Finish a job that will never run, if it is still queued."""
        with self._condition:
            if self._pending is job:
                self._pending = None
        job.cancel(CancelReason.SHUTDOWN)
        self._complete(job, PlanResult(Outcome.PREEMPTED, seed=job.request.config.seed))

    def _loop(self) -> None:
        if self._warm_up is not None:
            try:
                self._warm_up()
            except Exception:  # noqa: BLE001 - a failed warm-up only costs time later
                self._log_error(f'warm-up failed:\n{traceback.format_exc()}')
        while True:
            with self._condition:
                while self._pending is None and not self._stopping:
                    self._condition.wait()
                if self._stopping:
                    return
                job, self._pending = self._pending, None
                job.started_at = time.monotonic()
                self._running = job
            try:
                if job.should_stop():
                    result = PlanResult(Outcome.PREEMPTED, seed=job.request.config.seed)
                else:
                    progress = {} if self._on_progress is None \
                        else {'on_generation': self._progress_callback(job)}
                    result = self._plan(job.request.problem, job.request.config,
                                        should_stop=job.should_stop, **progress)
            except Exception:  # noqa: BLE001 - a bug in the core must not end the service
                self._log_error(f'request {job.number}: the planner raised:\n'
                                f'{traceback.format_exc()}')
                result = PlanResult(Outcome.NO_VALID_PATH,
                                    'the planner failed with an internal error (see the log)')
            with self._condition:
                self._running = None
            self._complete(job, result)

    def _progress_callback(self, job: PlanJob) -> ProgressThrottle:
        """Return the throttled ``on_generation`` callback of one job."""
        failed = False

        def report(progress: Progress) -> None:
            nonlocal failed
            if job.should_stop() or failed:
                return
            try:
                self._on_progress(job, progress)
            except Exception:  # noqa: BLE001 - a failed report must not end the plan
                failed = True  # logged once, not five times a second
                self._log_error(f'request {job.number}: reporting progress raised (no more '
                                f'progress reports for it):\n{traceback.format_exc()}')
        return ProgressThrottle(report, self._progress_period)

    def _complete(self, job: PlanJob, result: PlanResult) -> None:
        if job.done:
            return
        result = reconcile(job, result)
        job._claim()
        job.result = result
        try:
            if self._on_finished is not None:
                self._on_finished(job)
        except Exception:  # noqa: BLE001 - the waiters must be woken whatever happens
            self._log_error(f'request {job.number}: reporting the result raised:\n'
                            f'{traceback.format_exc()}')
        job._finish(result)
