"""Tests of ros.requests.worker and its job: one owned thread, preemption, watchdog, no graph."""

from __future__ import annotations

from collections.abc import Iterator
import math
import threading
import time
from typing import Any

import numpy as np
import pytest
from support.ros_results import fake_result
from support.waiting import wait_for
from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import PRESETS
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario
from trajga_ros.planning import PlanResult
from trajga_ros.ros.requests.job import CancelReason, PlanJob, PlanRequest, reconcile
from trajga_ros.ros.requests.progress import Progress, ProgressThrottle
from trajga_ros.ros.requests.worker import PlanWorker

pytestmark = pytest.mark.timeout(60)

PROBLEM = load_scenario(config_path('scenarios', 'paper_one_obstacle_neg.yaml')).problem
QUICK = PRESETS['default'].with_overrides(seed=1, generations=20)
#: Runs until cancelled (no stagnation stop, a budget far away).
ENDLESS = PRESETS['default'].with_overrides(seed=1, generations=10**8, stagnation_generations=0,
                                            max_planning_time=30.0)


def request(config: Any = QUICK, tag: Any = None) -> PlanRequest:
    return PlanRequest(PROBLEM, config, tag)


def polling_plan(result_when_stopped: Outcome = Outcome.PREEMPTED,
                 hold: threading.Event | None = None) -> Any:
    """Return a fake planner that works until ``should_stop``, then (after ``hold``) ends so."""
    def plan(problem: Any, config: Any, should_stop: Any) -> PlanResult:
        generations = 0
        while not should_stop():
            generations += 1
            time.sleep(0.001)
        if hold is not None:
            hold.wait(5.0)
        return fake_result(result_when_stopped, generations=generations, plan_time_s=0.1)
    return plan


class Recorder:
    """Collect finished jobs, noting whether their waiters were still asleep."""

    def __init__(self) -> None:
        self.jobs: list[PlanJob] = []
        self.errors: list[str] = []
        self.woken_early = False

    def __call__(self, job: PlanJob) -> None:
        self.woken_early |= job.done
        self.jobs.append(job)


@pytest.fixture
def recorder() -> Recorder:
    return Recorder()


@pytest.fixture
def make_worker(recorder: Recorder) -> Iterator[Any]:
    workers: list[PlanWorker] = []

    def make(**kwargs: Any) -> PlanWorker:
        worker = PlanWorker(recorder, log_error=recorder.errors.append, **kwargs)
        worker.start()
        workers.append(worker)
        return worker

    yield make
    for worker in workers:
        assert worker.stop(10.0), 'the worker thread did not end'


def test_a_request_is_planned_and_reported_before_the_caller_wakes(
        make_worker: Any, recorder: Recorder) -> None:
    worker = make_worker()
    submitted = request(tag='a')
    job = worker.submit(submitted)
    result = job.wait(20.0)
    assert result is not None and result.outcome is Outcome.SUCCEEDED
    assert len(result.joint_path) > 1
    assert recorder.jobs == [job] and not recorder.woken_early
    assert job.request is submitted and job.request.tag == 'a'
    assert job.number == 1 and worker.next_number() == 2


def test_a_newer_request_preempts_the_running_plan(make_worker: Any) -> None:
    worker = make_worker()
    first = worker.submit(request(ENDLESS))
    assert wait_running(worker, first)
    second = worker.submit(request(QUICK))
    result = first.wait(20.0)  # a liveness bound: within a generation of the endless plan
    assert result is not None
    assert result.outcome is Outcome.PREEMPTED
    assert 'preempted by a newer request' in result.reason
    assert result.trajectory is None and len(result.joint_path) == 0
    assert first.cancel_reason is CancelReason.PREEMPTED
    second_result = second.wait(20.0)
    assert second_result is not None and second_result.outcome is Outcome.SUCCEEDED


def test_a_waiting_request_replaced_before_it_starts_is_preempted(make_worker: Any) -> None:
    hold = threading.Event()
    worker = make_worker(plan_function=polling_plan(hold=hold))
    running = worker.submit(request())
    assert wait_running(worker, running)
    waiting = worker.submit(request())
    newest = worker.submit(request())
    hold.set()
    result = waiting.wait(1.0)
    assert result is not None and result.outcome is Outcome.PREEMPTED
    assert 'before it started' in result.reason
    assert running.wait(5.0).outcome is Outcome.PREEMPTED
    assert wait_running(worker, newest)


def test_the_watchdog_turns_an_overrunning_search_into_timed_out(make_worker: Any) -> None:
    worker = make_worker(plan_function=polling_plan(Outcome.PREEMPTED))
    job = worker.submit(request(QUICK.with_overrides(max_planning_time=0.2)))
    assert wait_running(worker, job)
    assert worker.enforce_deadline(grace=0.1) is None  # not yet
    assert wait_for(lambda: worker.enforce_deadline(grace=0.1), 5.0) is job
    assert time.monotonic() - job.started_at >= 0.3
    result = job.wait(5.0)
    assert result.outcome is Outcome.TIMED_OUT
    assert 'max_planning_time 0.2 s' in result.reason and 'watchdog' in result.reason


def test_a_feasible_path_stopped_by_the_watchdog_is_a_success_that_says_so(
        make_worker: Any) -> None:
    worker = make_worker(plan_function=polling_plan(Outcome.SUCCEEDED))
    job = worker.submit(request(QUICK.with_overrides(max_planning_time=0.05)))
    assert wait_running(worker, job)
    assert wait_for(worker.enforce_deadline, 5.0) is job  # once past its budget
    result = job.wait(5.0)
    assert result.outcome is Outcome.SUCCEEDED
    assert 'watchdog' in result.note and 'best collision-free path found so far' in result.note


def test_an_abandoned_result_is_marked_for_the_reporter(make_worker: Any,
                                                        recorder: Recorder) -> None:
    release = threading.Event()

    def stuck(problem: Any, config: Any, should_stop: Any) -> PlanResult:
        release.wait(5.0)  # ignores should_stop, like code outside the GA loop
        return fake_result(Outcome.SUCCEEDED, generations=1)

    worker = make_worker(plan_function=stuck)
    job = worker.submit(request())
    assert job.wait(0.05) is None
    job.cancel(CancelReason.TIMEOUT)
    assert job.abandon()
    release.set()
    assert job.wait(5.0) is not None
    assert recorder.jobs == [job] and job.abandoned


def test_stop_cancels_the_running_plan_and_joins(recorder: Recorder) -> None:
    worker = PlanWorker(recorder, plan_function=polling_plan())
    worker.start()
    job = worker.submit(request())
    assert wait_running(worker, job)
    assert worker.stop(5.0)
    assert not worker.alive
    result = job.wait(0.0)
    assert result.outcome is Outcome.PREEMPTED and 'shutting down' in result.reason
    late = worker.submit(request())
    assert late.wait(1.0).outcome is Outcome.PREEMPTED


def test_a_failing_planner_is_an_internal_error_and_the_worker_goes_on(
        make_worker: Any, recorder: Recorder) -> None:
    calls = []

    def flaky(problem: Any, config: Any, should_stop: Any) -> PlanResult:
        calls.append(1)
        if len(calls) == 1:
            raise RuntimeError('boom\nin the core')
        return PlanResult(Outcome.SUCCEEDED, cost=1.0, joint_path=np.zeros((2, 2)))

    worker = make_worker(plan_function=flaky)
    job = worker.submit(request())
    result = job.wait(5.0)
    assert result.outcome is Outcome.INTERNAL_ERROR, result
    assert result.reason.startswith('the planner raised RuntimeError: boom in the core')
    assert '\n' not in result.reason and result.seed == QUICK.seed
    assert recorder.jobs[0].result is result  # reported as such, too
    assert any('boom' in error and 'Traceback' in error for error in recorder.errors)
    assert worker.submit(request()).wait(5.0).outcome is Outcome.SUCCEEDED
    assert worker.alive


def test_an_internal_error_is_kept_when_the_job_was_cancelled(make_worker: Any) -> None:
    def fails_when_stopped(problem: Any, config: Any, should_stop: Any) -> PlanResult:
        while not should_stop():
            time.sleep(0.001)
        raise ValueError('a bug in the cancel path')

    worker = make_worker(plan_function=fails_when_stopped)
    job = worker.submit(request())
    assert wait_running(worker, job)
    job.cancel(CancelReason.PREEMPTED)
    result = job.wait(5.0)
    assert result.outcome is Outcome.INTERNAL_ERROR
    assert 'ValueError: a bug in the cancel path' in result.reason


def test_the_reporter_may_replace_the_result_its_waiters_get() -> None:
    replaced = PlanResult(Outcome.INTERNAL_ERROR, 'publishing the plan raised OSError')
    worker = PlanWorker(lambda job: replaced,
                        plan_function=lambda *a, **k: PlanResult(Outcome.SUCCEEDED))
    worker.start()
    try:
        job = worker.submit(request())
        assert job.wait(5.0) is replaced and job.result is replaced
    finally:
        assert worker.stop(5.0)


def test_warm_up_runs_before_the_first_job(make_worker: Any) -> None:
    order = []
    worker = make_worker(warm_up=lambda: order.append('warm'),
                         plan_function=lambda *a, **k: order.append('plan') or PlanResult(
                             Outcome.SUCCEEDED))
    worker.submit(request()).wait(5.0)
    assert order == ['warm', 'plan']


def wait_running(worker: PlanWorker, job: PlanJob, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while worker.running is not job:
        if time.monotonic() > deadline:
            return False
        time.sleep(0.002)
    return True


# --- progress ---------------------------------------------------------------------------------

def test_the_throttle_passes_the_first_generation_then_one_per_period() -> None:
    now = [100.0]
    reports: list[Progress] = []
    throttle = ProgressThrottle(reports.append, period=0.25, clock=lambda: now[0])
    for generation in range(1, 21):  # a generation every 0.0625 s (exact in binary)
        throttle(generation, 1.5, True, 0.0625 * generation)
        now[0] += 0.0625
    assert [p.generation for p in reports] == [1, 5, 9, 13, 17]
    assert reports[0] == Progress(1, 1.5, True, 0.0625)


def test_progress_is_reported_throttled_while_the_real_planner_runs(make_worker: Any) -> None:
    seen: list[tuple[PlanJob, Progress]] = []
    worker = make_worker(on_progress=lambda job, progress: seen.append((job, progress)),
                         progress_period=0.05)
    config = PRESETS['paper'].with_overrides(seed=1, generations=300)
    job = worker.submit(request(config))
    result = job.wait(20.0)
    assert result is not None and result.outcome is Outcome.SUCCEEDED
    assert seen and all(reported is job for reported, _ in seen)
    generations = [progress.generation for _, progress in seen]
    assert generations[0] == 1 and generations == sorted(set(generations))
    assert generations[-1] <= result.generations
    assert len(seen) <= result.plan_time_s / 0.05 + 2  # throttled, not once per generation
    # The GA's best T is that of the coarse path it scored, not quite the reported path's.
    assert seen[-1][1].feasible and math.isfinite(seen[-1][1].best_cost)


def test_no_on_generation_is_passed_without_a_progress_callback(make_worker: Any) -> None:
    received: list[dict[str, Any]] = []

    def planner(problem: Any, config: Any, **kwargs: Any) -> PlanResult:
        received.append(kwargs)
        return PlanResult(Outcome.SUCCEEDED)

    make_worker(plan_function=planner).submit(request()).wait(5.0)
    assert list(received[0]) == ['should_stop']


def test_a_failing_progress_report_is_logged_once_and_the_plan_goes_on(
        make_worker: Any, recorder: Recorder) -> None:
    calls = []

    def report(job: PlanJob, progress: Progress) -> None:
        calls.append(progress)
        raise RuntimeError('no publisher')

    def planner(problem: Any, config: Any, should_stop: Any, on_generation: Any) -> PlanResult:
        for generation in range(1, 6):
            on_generation(generation, 1.0, True, 0.01 * generation)
        return fake_result(Outcome.SUCCEEDED, generations=5)

    worker = make_worker(plan_function=planner, on_progress=report, progress_period=0.0)
    result = worker.submit(request()).wait(5.0)
    assert result.outcome is Outcome.SUCCEEDED and result.generations == 5
    assert len(calls) == 1
    assert len(recorder.errors) == 1 and 'no publisher' in recorder.errors[0]


def test_no_progress_is_reported_once_the_job_is_cancelled(make_worker: Any) -> None:
    seen: list[Progress] = []

    def planner(problem: Any, config: Any, should_stop: Any, on_generation: Any) -> PlanResult:
        on_generation(1, 1.0, True, 0.0)
        while not should_stop():
            time.sleep(0.001)
        on_generation(2, 1.0, True, 0.1)  # the generation that sees the cancel
        return fake_result(Outcome.PREEMPTED, generations=2)

    worker = make_worker(plan_function=planner, progress_period=0.0,
                         on_progress=lambda job, progress: seen.append(progress))
    job = worker.submit(request())
    assert wait_running(worker, job)
    assert wait_for_count(seen, 1)
    job.cancel(CancelReason.PREEMPTED)
    assert job.wait(5.0).outcome is Outcome.PREEMPTED
    assert [p.generation for p in seen] == [1]


def wait_for_count(items: list[Any], count: int, timeout: float = 5.0) -> bool:
    deadline = time.monotonic() + timeout
    while len(items) < count:
        if time.monotonic() > deadline:
            return False
        time.sleep(0.002)
    return True


def test_a_job_canceled_by_its_client_ends_canceled(make_worker: Any) -> None:
    worker = make_worker()
    job = worker.submit(request(ENDLESS))
    assert wait_running(worker, job)
    job.cancel(CancelReason.CANCELED)
    job.cancel(CancelReason.PREEMPTED)  # the first reason is kept
    result = job.wait(5.0)
    assert result is not None and result.outcome is Outcome.CANCELED
    assert result.reason.startswith('canceled by the client after ')
    assert result.trajectory is None and len(result.joint_path) == 0
    queued = PlanJob(request(), 9)
    queued.cancel(CancelReason.CANCELED)
    assert reconcile(queued, PlanResult(Outcome.PREEMPTED)).reason \
        == 'canceled by the client before it started'
