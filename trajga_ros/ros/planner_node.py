"""
The planner node ``trajga_planner``: plans on request in a worker thread, publishes the plan.

Interfaces (``INTERFACES.md``): subscriptions ``start_pose``, ``target_pose``, ``obstacles``,
``joint_states``; services ``plan`` (nav_msgs/GetPlan) and ``plan_latest`` (std_srvs/Trigger);
the publishers of :mod:`trajga_ros.ros.publishers`: ``joint_trajectory``, ``planned_path``,
``plan_status`` (every request's outcome, reason and figures, which a GetPlan caller, whose
response has no message field, reads its reason from, matched by its goal's ``header.stamp``),
``planner_markers`` and ``/diagnostics`` (progress every :data:`PROGRESS_PERIOD` seconds while
the GA runs, the outcome when a request ends; :mod:`trajga_ros.ros.status`).

This module is the shell: a request is read into a :class:`~trajga_ros.ros.request.Request`
(refused at once with a reason when its inputs are bad, leaving a running plan alone), planned
by the :class:`~trajga_ros.ros.worker.PlanWorker`, and its result published and answered.

Threads. The GA runs in one owned worker thread that the node starts, and stops and joins in
:meth:`PlannerNode.destroy_node`. A service callback reads its request, submits it, and waits
on the job's event with a bound (``max_planning_time`` plus :data:`ANSWER_GRACE`): the services
are in a reentrant callback group, so a newer request gets a thread of the multi-threaded
executor while an older caller waits, and preempts it (the GA polls the cancel flag between
generations; the older caller is answered PREEMPTED). The subscriptions only store messages, in
their own mutually exclusive group, and the watchdog timer has its own group, so neither queues
behind a waiting caller; the parameter services stay in the node's default group. An exception
while reading a request or planning it is answered INTERNAL_ERROR, and the node goes on.
"""

from __future__ import annotations

from collections.abc import Callable
import sys
import threading
import traceback
from typing import Any

from geometry_msgs.msg import PoseStamped
from nav_msgs.srv import GetPlan
import numpy as np
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import time_parameterise
from trajga_ros.io.serialize import summary_line
from trajga_ros.planning import plan, PlanResult
from trajga_ros.ros import conversions, status
from trajga_ros.ros.executor import ThreadedExecutor
from trajga_ros.ros.job import internal_error, PlanJob
from trajga_ros.ros.node_support import declare_parameters, spin_node, watch_parameters
from trajga_ros.ros.parameters import PLANNER_PARAMETERS, PlannerSettings
from trajga_ros.ros.progress import Progress
from trajga_ros.ros.publishers import PlannerPublishers
from trajga_ros.ros.request import (
    LatestInputs,
    read_get_plan,
    read_latest,
    Request,
    RequestRefused,
    Snapshot,
    start_offset,
)
from trajga_ros.ros.worker import PlanFunction, PlanWorker

#: Threads of the executor: each caller waiting for its plan holds one (a preempted caller is
#: answered within a generation, so rarely more than two wait at once); subscriptions, the
#: watchdog and the parameter services must still find a free one.
EXECUTOR_THREADS = 8
#: Period (s) of the watchdog timer.
WATCHDOG_PERIOD = 0.1
#: The watchdog cancels a plan this long (s) after its max_planning_time.
WATCHDOG_GRACE = 0.5
#: A caller waits this long (s) beyond max_planning_time, then is answered TIMED_OUT.
ANSWER_GRACE = 10.0
#: A trajectory starting farther (rad) from the arm's current state gets a warning (MoveIt's
#: default allowed start tolerance).
START_WARNING_TOLERANCE = 0.01
#: Period (s) of the progress statuses on /diagnostics while the GA runs: five a second
#: (diagnostic_updater's default is once a second, but a plan lasts only a few).
PROGRESS_PERIOD = 0.2

#: Reads a request's inputs (start, target, obstacles) from the latest messages.
InputReader = Callable[[Request, Snapshot], None]


def _warm_up() -> None:
    """Import toppra (about a second) before the first request needs it."""
    time_parameterise(np.array([[0.0, 0.0], [0.1, 0.1]]), 1.0, 1.0)


class PlannerNode(Node):
    """
    Plan collision-free trajectories of the two-link arm on request (see the module docstring).

    :param node_name: the node's name.
    :param plan_function: the planner run by the worker (default
        :func:`trajga_ros.planning.plan`; injectable for tests), called with the keywords
        ``should_stop`` and ``on_generation``.
    :param kwargs: passed to :class:`rclpy.node.Node` (``context``, ``parameter_overrides``...).
    :raises ConfigurationError: when a parameter is refused; the error is logged first.
    """

    def __init__(self, node_name: str = 'trajga_planner', *,
                 plan_function: PlanFunction = plan, **kwargs: Any) -> None:
        super().__init__(node_name, **kwargs)
        self._worker: PlanWorker | None = None
        self._lock = threading.Lock()
        self._settings = declare_parameters(self, PLANNER_PARAMETERS,
                                            PlannerSettings.from_values)
        watch_parameters(self, PLANNER_PARAMETERS, PlannerSettings.from_values,
                         self._apply_settings)
        self._inputs = LatestInputs()
        self._outputs = PlannerPublishers(self)

        # The subscriptions only store messages (a new target may submit an auto_plan).
        self._inputs.subscribe(self, self._on_target_pose, MutuallyExclusiveCallbackGroup())
        services = ReentrantCallbackGroup()
        self.create_service(GetPlan, 'plan', self._on_plan, callback_group=services)
        self.create_service(Trigger, 'plan_latest', self._on_plan_latest,
                            callback_group=services)
        self.create_timer(WATCHDOG_PERIOD, self._on_watchdog,
                          callback_group=MutuallyExclusiveCallbackGroup())

        self._worker = PlanWorker(self._on_plan_finished, plan_function=plan_function,
                                  log_error=lambda text: self.get_logger().error(text),
                                  warm_up=_warm_up, on_progress=self._on_progress,
                                  progress_period=PROGRESS_PERIOD)
        self._worker.start()
        self.get_logger().info(f'ready: {self._settings.describe()}')

    @property
    def settings(self) -> PlannerSettings:
        """The validated parameters in force."""
        with self._lock:
            return self._settings

    @property
    def planning(self) -> bool:
        """True while the worker thread runs a plan."""
        return self._worker is not None and self._worker.running is not None

    def _apply_settings(self, settings: PlannerSettings, parameters: list[Parameter]) -> None:
        with self._lock:
            self._settings = settings
        changed = ', '.join(f'{p.name}={p.value!r}' for p in parameters)
        self.get_logger().info(f'parameters changed, used from the next request: {changed}')

    # --- inputs and services ------------------------------------------------------------------

    def _on_target_pose(self, msg: PoseStamped) -> None:
        if self.settings.auto_plan:
            self._handle('auto_plan', read_latest, wait=False)

    def _on_plan(self, request: GetPlan.Request, response: GetPlan.Response
                 ) -> GetPlan.Response:
        """Plan from ``start`` (the arm's state when its frame_id is empty) to ``goal``."""
        def read(call: Request, inputs: Snapshot) -> None:
            read_get_plan(call, request.goal, request.start, inputs)

        call, result = self._handle('plan', read, stamp=request.goal.header.stamp)
        succeeded = result.outcome is Outcome.SUCCEEDED
        response.plan = conversions.ee_path_to_path(
            result.ee_path if succeeded else np.zeros((0, 2)), call.settings.frame_id,
            self.get_clock().now().to_msg(), result.joint_path.sum(axis=1) if succeeded else None)
        return response

    def _on_plan_latest(self, request: Trigger.Request, response: Trigger.Response
                        ) -> Trigger.Response:
        """Plan from the latest start (or the arm's state) to the latest target."""
        call, result = self._handle('plan_latest', read_latest)
        response.success = result.outcome is Outcome.SUCCEEDED
        response.message = f'{summary_line(result)} [request {call.number}]'
        return response

    def _on_watchdog(self) -> None:
        job = self._worker.enforce_deadline(WATCHDOG_GRACE)
        if job is not None:
            self.get_logger().warning(
                f'request {job.number}: still planning {WATCHDOG_GRACE:g} s past '
                f'max_planning_time {job.request.config.max_planning_time:g} s: cancelled by '
                f'the watchdog')

    # --- requests -----------------------------------------------------------------------------

    def _handle(self, source: str, read: InputReader, *, wait: bool = True,
                stamp: Any = None) -> tuple[Request, PlanResult | None]:
        """
        Read a request, plan it in the worker and (if ``wait``) wait for the result.

        :param source: the service or trigger (``plan``, ``plan_latest``, ``auto_plan``).
        :param read: fills the request's start, target and obstacles; raises
            :class:`RequestRefused`.
        :return: the request and its result (for ``wait=False`` and an accepted request: None,
            the result being reported by the worker).
        """
        call = Request(self._worker.next_number(), source, self.settings, stamp)
        try:
            read(call, self._inputs.snapshot())
            call.build_problem()
        except RequestRefused as refusal:
            return call, self._answer(call, PlanResult(refusal.outcome, refusal.reason))
        except ValueError as exc:
            return call, self._answer(call, PlanResult(Outcome.INVALID_INPUT, str(exc)))
        except Exception as exc:  # noqa: BLE001 - the service must answer whatever happens
            self.get_logger().error(f'request {call.number}: reading it raised:\n'
                                    f'{traceback.format_exc()}')
            return call, self._answer(call, internal_error(exc, 'reading the request raised'))
        job = self._worker.submit(call, call.number)
        return call, (self._wait(job) if wait else None)

    def _wait(self, job: PlanJob) -> PlanResult:
        result = job.wait_or_abandon(ANSWER_GRACE)
        if job.abandoned:  # the worker will discard the late result: report this one
            self._answer(job.request, result)
            self._publish_markers(job.request, result)
        return result

    def _answer(self, call: Request, result: PlanResult) -> PlanResult:
        """Log a finished request in one line and publish its status."""
        line = status.log_line(call, result)
        if result.outcome is Outcome.SUCCEEDED:
            self.get_logger().info(line)
        else:
            self.get_logger().warning(line)
        self._outputs.publish_result(call, result)
        return result

    def _on_plan_finished(self, job: PlanJob) -> PlanResult | None:
        """Publish a successful plan and report every result (called in the worker thread)."""
        call, result = job.request, job.result
        if job.abandoned:
            self.get_logger().warning(f'request {job.number}: {result.outcome.name} came too '
                                      f'late, its caller was answered TIMED_OUT: discarded')
            return None
        if result.outcome is Outcome.SUCCEEDED and result.trajectory is not None:
            try:
                self._publish_plan(call, result)
            except Exception as exc:  # noqa: BLE001 - a success not sent is not a success
                self.get_logger().error(f'request {job.number}: publishing the plan raised:\n'
                                        f'{traceback.format_exc()}')
                result = internal_error(exc, 'publishing the plan raised', result.seed)
        self._answer(call, result)
        self._publish_markers(call, result)
        return result

    def _publish_plan(self, call: Request, result: PlanResult) -> None:
        self._inputs.start_pose_used(call.start_msg)
        if call.start_source != 'joint_states':
            offset = start_offset(self._inputs.snapshot().joint_state, call.settings,
                                  result.joint_path[0])
            if offset is not None and offset > START_WARNING_TOLERANCE:
                self.get_logger().warning(
                    f'request {call.number}: the trajectory starts {offset:.3f} rad from the '
                    f"arm's current state; a controller may refuse it")
        self._outputs.publish_plan(call, result)

    def _publish_markers(self, call: Request, result: PlanResult) -> None:
        try:
            self._outputs.publish_markers(call, result)
        except Exception as exc:  # noqa: BLE001 - a picture must not cost the caller an answer
            self.get_logger().error(f'request {call.number}: the markers failed: {exc!r}')

    def _on_progress(self, job: PlanJob, progress: Progress) -> None:
        """Publish where the running plan stands (worker thread, a few times a second)."""
        self._outputs.publish_progress(job.request, progress)

    # --- lifecycle ----------------------------------------------------------------------------

    def stop_planning(self, timeout: float = 10.0) -> None:
        """Cancel every plan (waiting callers are answered PREEMPTED) and join the worker."""
        if self._worker is not None and not self._worker.stop(timeout):
            self.get_logger().error(f'the planning thread did not end within {timeout:g} s')

    def destroy_node(self) -> None:
        """Stop and join the worker thread, then destroy the node."""
        self.stop_planning()
        super().destroy_node()


def main(args: list[str] | None = None) -> int:
    """
    Run the planner node until interrupted (the ``planner_node`` executable).

    :param args: command-line arguments (default: ``sys.argv``), e.g. ``--ros-args
        --params-file config/planner.yaml``.
    :return: the exit status: 0, or 1 when a parameter was refused at start-up.
    """
    # Service callbacks wait for their plan, so they need threads of their own (see
    # EXECUTOR_THREADS); ThreadedExecutor is rclpy's MultiThreadedExecutor without its
    # duplicate dispatch (ros2/rclpy#1452), which delays callbacks by seconds here.
    return spin_node(PlannerNode, args, lambda: ThreadedExecutor(EXECUTOR_THREADS))


if __name__ == '__main__':
    sys.exit(main())
