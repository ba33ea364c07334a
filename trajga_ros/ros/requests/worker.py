"""
The planner node's one worker thread: it runs one plan at a time, newest request first.

Submitting a request preempts the plan that is running (its job's cancel flag is set; the GA
polls it between generations) and replaces a job still waiting to start (finished at once as
PREEMPTED). Whoever waits for a job gets a result in bounded time: a caller that gives up
abandons its job (:mod:`trajga_ros.ros.requests.job`), whose late result is then never delivered. A
job whose plan runs past its budget is cancelled by :meth:`PlanWorker.enforce_deadline` (the node's
watchdog timer). While a job plans, its progress is reported at most every ``progress_period``
seconds (:mod:`trajga_ros.ros.requests.progress`). An exception inside planning is the outcome
INTERNAL_ERROR, with the exception's text in the reason, and the thread goes on serving. No ROS
here, so the threading is unit-tested without a graph.
"""

from __future__ import annotations

from collections.abc import Callable
import threading
import time
import traceback

from trajga_ros.core.outcome import Outcome
from trajga_ros.planning import plan, PlanResult
from trajga_ros.ros.requests.job import CancelReason, internal_error, PlanJob, Plannable, reconcile
from trajga_ros.ros.requests.progress import Progress, PROGRESS_PERIOD, ProgressThrottle

#: ``plan_function(problem, config, should_stop=..., on_generation=...) -> PlanResult``, like
#: :func:`trajga_ros.planning.plan`; ``on_generation`` is only passed by a worker given
#: ``on_progress``.
PlanFunction = Callable[..., PlanResult]


class PlanWorker:
    """
    One owned thread that plans the newest request; start it, and stop it before destruction.

    :param on_finished: called with every finished job, in the thread that finished it (the
        worker, or a submitter for a job replaced before it started), before its waiters wake.
        It must check :attr:`PlanJob.abandoned` before acting on the result. It may return a
        result that replaces the job's (e.g. INTERNAL_ERROR when publishing the plan failed);
        None keeps it.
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

    def __init__(self, on_finished: Callable[[PlanJob], PlanResult | None] | None = None, *,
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

    def submit(self, request: Plannable, number: int | None = None) -> PlanJob:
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
            except Exception as exc:  # noqa: BLE001 - a bug in the core must not end the service
                self._log_error(f'request {job.number}: the planner raised:\n'
                                f'{traceback.format_exc()}')
                result = internal_error(exc, seed=job.request.config.seed)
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
        job.claim()
        job.result = result
        try:
            replacement = self._on_finished(job) if self._on_finished is not None else None
            if replacement is not None:
                result = replacement
        except Exception:  # noqa: BLE001 - the waiters must be woken whatever happens
            self._log_error(f'request {job.number}: reporting the result raised:\n'
                            f'{traceback.format_exc()}')
        job.finish(result)
