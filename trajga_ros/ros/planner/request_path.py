"""
The planner node's one request path: read a request, plan it in the worker, send it, answer.

Every entry point (``plan``, ``plan_latest``, ``auto_plan``, ``compute_trajectory``,
``plan_trajectory``) goes through :class:`RequestPath`: :meth:`RequestPath.prepare` reads a
:class:`~trajga_ros.ros.requests.request.Request` from the latest inputs and builds its problem (a
bad input is refused at once with its outcome and reason, leaving a running plan alone);
:meth:`RequestPath.submit` hands it to the :class:`~trajga_ros.ros.requests.worker.PlanWorker` (the
newest request preempts the running plan); :meth:`RequestPath.wait` waits a bounded time for
the result. When the worker finishes a job, a successful plan is sent on ``joint_trajectory``
(unless the request is plan only), in the arm's joint convention (joint signs applied); a plan
whose execution is followed (the action's ``execute``) is sent by its goal's thread instead,
once the arm's controller is there (:mod:`trajga_ros.ros.planner.typed_interface`), and followed
(:mod:`trajga_ros.ros.execution.execution`). Every result gets one log line, its ``plan_status``
and ``/diagnostics`` status, and its markers.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
import dataclasses
import time
import traceback
from typing import Any

from rclpy.node import Node
from trajectory_msgs.msg import JointTrajectory
from trajga_ros.core.outcome import Outcome
from trajga_ros.planning import joint_space, PlanResult
from trajga_ros.ros.execution.execution import execution_limits, ExecutionFollower, Executions
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.planner import status
from trajga_ros.ros.planner.publishers import PlannerPublishers
from trajga_ros.ros.requests.inputs import LatestInputs, Snapshot
from trajga_ros.ros.requests.job import internal_error, PlanJob
from trajga_ros.ros.requests.progress import Progress
from trajga_ros.ros.requests.request import Request, RequestRefused, start_offset, START_TOLERANCE
from trajga_ros.ros.requests.worker import PlanFunction, PlanWorker
from trajga_ros.ros.support.parameters import PlannerSettings

#: A caller waits this long (s) beyond max_planning_time, then is answered TIMED_OUT.
ANSWER_GRACE = 10.0

#: Reads a request's inputs (start, target, obstacles) from the latest messages.
InputReader = Callable[[Request, Snapshot], None]


def _warm_up() -> None:
    """
    Import what a plan may need later, in the worker's thread before its first job.

    The compiled kernels are loaded by the node before it reports ready
    (:func:`trajga_ros.planning.warm.warm_up`); scipy's graph search (0.1-0.2 s to import) is
    needed only by the joint-space search, which the core imports when it first runs: here it is
    paid before any request instead.
    """
    import scipy.sparse.csgraph  # noqa: F401


def dispatch(two_link: PlanFunction, chain: PlanFunction) -> PlanFunction:
    """
    Return the worker's planner: ``chain`` for a joint-space problem, else ``two_link``.

    Both take ``(problem, config, should_stop=..., on_generation=...)``, so the worker's
    preemption, cancel, watchdog and progress apply to either.
    """
    def run(problem: Any, config: Any, **kwargs: Any) -> PlanResult:
        planner = chain if isinstance(problem, joint_space.JointSpaceProblem) else two_link
        return planner(problem, config, **kwargs)
    return run


class RequestPath:
    """
    Read, plan, send and answer the requests of one node (see the module docstring).

    :param node: the planner node: its logger, clock and publishers.
    :param settings: returns the settings in force.
    :param plan_function: the planner run by the worker.
    :param progress_period: seconds between two progress reports of a running plan.
    :param chain_plan_function: the planner of a chain's joint-space problem.
    """

    def __init__(self, node: Node, settings: Callable[[], PlannerSettings],
                 plan_function: PlanFunction, progress_period: float,
                 chain_plan_function: PlanFunction = joint_space.plan) -> None:
        self._node = node
        self._settings = settings
        self._log = node.get_logger()
        self.inputs = LatestInputs()
        self.executions = Executions()
        # The heartbeat is quiet while an execution is followed, as while a plan runs.
        self.outputs = PlannerPublishers(
            node, busy=lambda: self.executions.current is not None)
        self._command = next(p for p in node.publishers if p.msg_type is JointTrajectory)
        #: Publishes a chain request's markers (the lead wires chain_markers here); None:
        #: a chain request publishes none.
        self.chain_markers: Callable[[Request, PlanResult], None] | None = None
        # A serial arm's picture (the scene, two coverings, the path: ~20 ms of CPU for the
        # Panda) is drawn by a thread of its own, and only while planner_markers has a
        # subscriber; the latest undrawn one waits for the first (draw_pending), so that a late
        # RViz still gets the latched picture.
        self._drawing = ThreadPoolExecutor(max_workers=1, thread_name_prefix='chain_markers')
        self._undrawn: tuple[Request, PlanResult] | None = None
        self._stopping = False
        self.worker = PlanWorker(self._on_plan_finished,
                                 plan_function=dispatch(plan_function, chain_plan_function),
                                 log_error=self._log.error, warm_up=_warm_up,
                                 on_progress=self._on_progress, progress_period=progress_period)

    def prepare(self, source: str, read: InputReader, *, stamp: Any = None,
                **fields: Any) -> tuple[Request, PlanResult | None]:
        """
        Read a request and build its problem.

        :param source: the entry point (``plan``, ``plan_trajectory``, ``auto_plan``...).
        :param read: fills the request's start, target and obstacles; raises
            :class:`RequestRefused`.
        :param stamp: the goal's stamp (identifies a GetPlan call's statuses).
        :param fields: other :class:`Request` fields (``send``, ``follow``, ``on_progress``).
        :return: the request, and None when it is ready to plan, else its answered refusal.
        """
        call = Request(self.worker.next_number(), source, self._settings(), stamp, **fields)
        try:
            read(call, self.inputs.snapshot())
            call.build_problem()
        except RequestRefused as refusal:
            return call, self._answer(call, PlanResult(refusal.outcome, refusal.reason))
        except ValueError as exc:
            return call, self._answer(call, PlanResult(Outcome.INVALID_INPUT, str(exc)))
        except Exception as exc:  # noqa: BLE001 - the service must answer whatever happens
            self._log.error(f'request {call.number}: reading it raised:\n'
                            f'{traceback.format_exc()}')
            return call, self._answer(call, internal_error(exc, 'reading the request raised'))
        return call, None

    def submit(self, call: Request) -> PlanJob:
        """Plan a request that was read: it preempts the running plan."""
        return self.worker.submit(call, call.number)

    def handle(self, source: str, read: InputReader, *, wait: bool = True,
               **fields: Any) -> tuple[Request, PlanResult | None]:
        """
        Read a request, plan it in the worker and (if ``wait``) wait for the result.

        :return: the request and its result (for ``wait=False`` and an accepted request: None,
            the result being reported by the worker).
        """
        call, refused = self.prepare(source, read, **fields)
        if refused is not None:
            return call, refused
        job = self.submit(call)
        return call, (self.wait(job) if wait else None)

    def wait(self, job: PlanJob) -> PlanResult:
        """Wait for a job's result, up to its budget plus :data:`ANSWER_GRACE` (s)."""
        result = job.wait_or_abandon(ANSWER_GRACE)
        if job.abandoned:  # the worker will discard the late result: report this one
            self._answer(job.request, result)
            self._publish_markers(job.request, result)
        return result

    def stop(self, timeout: float) -> bool:
        """Stop following and planning (answered PREEMPTED); return True once joined."""
        self.executions.stop_all('the planner is shutting down')
        self._stopping = True  # a picture being drawn may find the node's handles gone
        self._drawing.shutdown(wait=False, cancel_futures=True)
        return self.worker.stop(timeout)

    def _answer(self, call: Request, result: PlanResult) -> PlanResult:
        """Log a finished request in one line and publish its status."""
        line = status.log_line(call, result)
        if result.outcome is Outcome.SUCCEEDED:
            self._log.info(line)
        else:
            self._log.warning(line)
        self.outputs.publish_result(call, result)
        return result

    def _on_plan_finished(self, job: PlanJob) -> PlanResult | None:
        """Send a successful plan and report every result (called in the worker thread)."""
        call, result = job.request, job.result
        if job.abandoned:
            self._log.warning(f'request {job.number}: {result.outcome.name} came too late, '
                              f'its caller was answered TIMED_OUT: discarded')
            return None
        # A plan whose execution is followed is sent by its goal's thread (see send).
        if result.outcome is Outcome.SUCCEEDED and result.trajectory is not None and call.send \
                and not call.follow:
            try:
                self.send(call, result)
            except Exception as exc:  # noqa: BLE001 - a success not sent is not a success
                self._log.error(f'request {job.number}: publishing the plan raised:\n'
                                f'{traceback.format_exc()}')
                result = internal_error(exc, 'publishing the plan raised', result.seed)
        self._answer(call, result)
        self._publish_markers(call, result)
        return result

    def trajectory_subscribers(self) -> int:
        """Return how many subscriptions (a controller, the fake arm) ``joint_trajectory`` has."""
        return self._command.get_subscription_count()

    def send(self, call: Request, result: PlanResult) -> ExecutionFollower | None:
        """
        Send a successful plan: the trajectory (joint signs applied) and the path.

        Called by the worker thread, or by the goal's thread for a plan it follows.

        :return: the follower of its execution when the request follows it (``follow``),
            fed the joint states from now on; None otherwise.
        """
        self.inputs.start_pose_used(call.start_msg)
        settings = call.settings
        offset = start_offset(self.inputs.snapshot().joint_state, settings,
                              result.joint_path[0], call)
        if call.start_source != 'joint_states' and offset is not None \
                and offset > START_TOLERANCE:
            self._log.warning(f'request {call.number}: the trajectory starts {offset:.3f} rad '
                              f"from the arm's current state; a controller may refuse it")
        signs = call.joint_signs
        # The publishers write the trajectory as given: give it in the arm's convention.
        sent = result if all(sign == 1 for sign in signs) else dataclasses.replace(
            result, trajectory=conversions.signed_trajectory(result.trajectory, signs))
        follower = ExecutionFollower(call.number, result.trajectory, time.monotonic(),
                                     execution_limits(settings), call.joint_names, signs,
                                     offset or 0.0) if call.follow else None
        self.outputs.publish_plan(call, sent)
        call.follower = follower
        self.executions.sent(call.number, call.source, follower)
        return follower

    def _publish_markers(self, call: Request, result: PlanResult) -> None:
        try:
            if call.chain is None:
                self.outputs.publish_markers(call, result)
            elif self.chain_markers is not None:
                self._undrawn = (call, result)
                self.draw_pending()
        except Exception as exc:  # noqa: BLE001 - a picture must not cost the caller an answer
            self._log.error(f'request {call.number}: the markers failed: {exc!r}')

    def draw_pending(self) -> None:
        """Draw the latest serial arm's picture not drawn yet, once someone subscribes."""
        pending = self._undrawn
        if pending is None or self.outputs.marker_subscribers() == 0:
            return
        self._undrawn = None
        try:
            self._drawing.submit(self._draw_chain, *pending)
        except RuntimeError:  # shutting down: no more pictures
            pass

    def _draw_chain(self, call: Request, result: PlanResult) -> None:
        """Publish a serial arm's markers (the drawing thread; a newer picture wins)."""
        try:
            if not self._stopping:
                self.chain_markers(call, result)
        except Exception as exc:  # noqa: BLE001 - a picture must not end the drawing thread
            if not self._stopping:
                self._log.error(f'request {call.number}: the markers failed: {exc!r}')

    def _on_progress(self, job: PlanJob, progress: Progress) -> None:
        """Publish where the running plan stands (worker thread, a few times a second)."""
        self.outputs.publish_progress(job.request, progress)
        if job.request.on_progress is not None:
            job.request.on_progress(progress)
