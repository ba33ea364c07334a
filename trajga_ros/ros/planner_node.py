"""
The planner node ``trajga_planner``: plans on request in a worker thread, publishes the plan.

Interfaces (``INTERFACES.md``): subscriptions ``start_pose``, ``target_pose``, ``obstacles``,
``joint_states``; services ``plan`` (nav_msgs/GetPlan) and ``plan_latest`` (std_srvs/Trigger);
publishers ``joint_trajectory`` (reliable, volatile) and ``planned_path`` (latched), plus
``plan_status`` (diagnostic_msgs/DiagnosticStatus, latched): the outcome, reason and figures of
every request, which a GetPlan caller (whose response has no message field) reads its reason
from, matched by its goal's ``header.stamp``.

Pictures and progress. ``planner_markers`` (visualization_msgs/MarkerArray, latched) shows the
scene and the plan of every request that reached planning, failures included
(:mod:`trajga_ros.ros.markers`). ``/diagnostics`` (diagnostic_msgs/DiagnosticArray) carries the
status ``<node name>: planning``: while the GA runs, its generation, best cost, feasibility and
elapsed time at most every :data:`PROGRESS_PERIOD` seconds (level OK), and when a request ends,
its outcome: OK on success (WARN when the search was cut short, see the note), WARN when
preempted by a newer request (nothing is wrong), ERROR otherwise, refusals included. The name is
absolute, as diagnostic_updater's is: diagnostic_aggregator and rqt_robot_monitor listen on
``/diagnostics`` whatever the namespace of the node; it can still be remapped.

Threads. The GA runs in one owned worker thread (:class:`~trajga_ros.ros.worker.PlanWorker`)
that the node starts, and stops and joins in :meth:`PlannerNode.destroy_node`. A service
callback validates its request, submits it, and waits on the job's event with a bound
(``max_planning_time`` plus a grace): the services are in a reentrant callback group, so a newer
request gets a thread of the multi-threaded executor while an older caller waits, and preempts it
(the GA polls the cancel flag between generations; the older caller is answered PREEMPTED). The
subscriptions only store messages, in their own mutually exclusive group, and the watchdog timer
has its own group, so neither queues behind a waiting caller; the parameter services stay in the
node's default group. A request refused by validation is answered at once and leaves a running
plan alone.
"""

from __future__ import annotations

from collections.abc import Callable
import math
import sys
import threading
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseArray, PoseStamped
from nav_msgs.msg import Path
from nav_msgs.srv import GetPlan
import numpy as np
from rcl_interfaces.msg import SetParametersResult
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup, ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import time_parameterise
from trajga_ros.planning import check_endpoint, plan, PlanResult
from trajga_ros.ros import conversions, markers
from trajga_ros.ros.executor import ThreadedExecutor
from trajga_ros.ros.node_support import (
    declare_parameters,
    LATCHED_QOS,
    parameter_values,
    RELIABLE_QOS,
    spin_node,
)
from trajga_ros.ros.parameters import PLANNER_PARAMETERS, PlannerSettings
from trajga_ros.ros.worker import (
    CancelReason,
    PlanFunction,
    PlanJob,
    PlanRequest,
    PlanWorker,
    Progress,
)
from visualization_msgs.msg import MarkerArray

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
#: Largest difference (rad) between the arm's joint state and the inverse kinematics of its
#: end-effector position for the state to be a start (same elbow branch, inside the limits).
JOINT_STATE_TOLERANCE = 1e-4
#: A trajectory starting farther (rad) from the arm's current state gets a warning (MoveIt's
#: default allowed start tolerance).
START_WARNING_TOLERANCE = 0.01
#: Period (s) of the progress statuses on /diagnostics while the GA runs: five a second
#: (diagnostic_updater's default is once a second, but a plan lasts only a few).
PROGRESS_PERIOD = 0.2
#: The diagnostics bus: absolute, where diagnostic_aggregator listens (see the module docstring).
DIAGNOSTICS_TOPIC = '/diagnostics'

#: A command: reliable, and volatile so that a late joiner never replays an old plan.
COMMAND_QOS = RELIABLE_QOS
#: Inputs: reliable (an obstacle list must not be lost), volatile (any publisher matches).
INPUT_QOS = RELIABLE_QOS
#: Diagnostics: reliable and volatile like diagnostic_updater's (the aggregator subscribes so).
DIAGNOSTICS_QOS = RELIABLE_QOS


class RequestRefused(Exception):
    """
    A request that fails validation, answered without planning.

    :param outcome: the outcome reported.
    :param reason: why, for a human.
    """

    def __init__(self, outcome: Outcome, reason: str) -> None:
        super().__init__(reason)
        self.outcome = outcome
        self.reason = reason


def _xy_text(xy: Any) -> str:
    if xy is None:
        return '?'
    return f'({xy[0]:.3f}, {xy[1]:.3f})'


def _warm_up() -> None:
    """Import toppra (about a second) before the first request needs it."""
    time_parameterise(np.array([[0.0, 0.0], [0.1, 0.1]]), 1.0, 1.0)


def status_level(result: PlanResult) -> bytes:
    """
    Return the diagnostic level of a finished request.

    :return: OK for a success, WARN for a success with a note (the search was cut short) and
        for PREEMPTED (a newer request superseded it: nothing is wrong), ERROR otherwise.
    """
    if result.outcome is Outcome.SUCCEEDED:
        return DiagnosticStatus.WARN if result.note else DiagnosticStatus.OK
    if result.outcome is Outcome.PREEMPTED:
        return DiagnosticStatus.WARN
    return DiagnosticStatus.ERROR


def progress_message(progress: Progress, generations: int) -> str:
    """
    Describe a running plan in one line.

    :param generations: the most generations the GA may run.
    :return: e.g. ``planning, generation 37/500, best T 110.2 deg, 0.41 s``.
    """
    best = f'best T {math.degrees(progress.best_cost):.1f} deg' if progress.feasible \
        else 'no feasible path yet'
    return (f'planning, generation {progress.generation}/{generations}, {best}, '
            f'{progress.elapsed_s:.2f} s')


def summary(result: PlanResult) -> str:
    """
    Describe a result in one line: ``OUTCOME: reason`` or the figures of a success.

    :return: e.g. ``SUCCEEDED: cost 108.89 deg (1.9004 rad), 0.048 s, 48 generations, ...``.
    """
    if result.outcome is not Outcome.SUCCEEDED:
        return f'{result.outcome.name}: {result.reason}'
    text = (f'{result.outcome.name}: cost {result.cost_deg:.2f} deg ({result.cost:.4f} rad), '
            f'{result.plan_time_s:.3f} s, {result.generations} generations')
    if result.trajectory is not None:
        text += (f', trajectory of {len(result.trajectory.t)} points over '
                 f'{result.trajectory.duration:.2f} s')
    if result.note:
        text += f'; {result.note}'
    return text


class PlannerNode(Node):
    """
    Plan collision-free trajectories of the two-link arm on request (see the module docstring).

    :param node_name: the node's name.
    :param plan_function: the planner run by the worker (default :func:`planner.plan`;
        injectable for tests), called with the keywords ``should_stop`` and ``on_generation``.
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
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)

        self._start_pose: PoseStamped | None = None
        self._start_pose_fresh = False
        self._target_pose: PoseStamped | None = None
        self._obstacles: PoseArray | None = None
        self._joint_state: JointState | None = None

        inputs = MutuallyExclusiveCallbackGroup()
        requests = ReentrantCallbackGroup()
        watchdog = MutuallyExclusiveCallbackGroup()
        self._trajectory_publisher = self.create_publisher(JointTrajectory, 'joint_trajectory',
                                                           COMMAND_QOS)
        self._path_publisher = self.create_publisher(Path, 'planned_path', LATCHED_QOS)
        self._status_publisher = self.create_publisher(DiagnosticStatus, 'plan_status',
                                                       LATCHED_QOS)
        self._markers_publisher = self.create_publisher(MarkerArray, 'planner_markers',
                                                        LATCHED_QOS)
        self._diagnostics_publisher = self.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                                            DIAGNOSTICS_QOS)
        # The markers of the newest request win: a job replaced before it started is finished
        # in the submitter's thread, which may come after the newer job has published.
        self._markers_lock = threading.Lock()
        self._markers_number = 0
        self.create_subscription(PoseStamped, 'start_pose', self._on_start_pose, INPUT_QOS,
                                 callback_group=inputs)
        self.create_subscription(PoseStamped, 'target_pose', self._on_target_pose, INPUT_QOS,
                                 callback_group=inputs)
        # Obstacles describe the scene, like a map: a latched publisher's last list must reach a
        # planner that starts (or restarts) after it. A transient_local subscription matches
        # only transient_local publishers, so a volatile one is kept beside it; a list that
        # arrives through both is stored twice, which is harmless. Start and target stay
        # volatile: a replayed old target must never trigger auto_plan after a restart.
        for qos in (INPUT_QOS, LATCHED_QOS):
            self.create_subscription(PoseArray, 'obstacles', self._on_obstacles, qos,
                                     callback_group=inputs)
        self.create_subscription(JointState, 'joint_states', self._on_joint_state,
                                 qos_profile_sensor_data, callback_group=inputs)
        self.create_service(GetPlan, 'plan', self._on_plan, callback_group=requests)
        self.create_service(Trigger, 'plan_latest', self._on_plan_latest,
                            callback_group=requests)
        self.create_timer(WATCHDOG_PERIOD, self._on_watchdog, callback_group=watchdog)

        self._worker = PlanWorker(self._on_plan_finished, plan_function=plan_function,
                                  log_error=lambda text: self.get_logger().error(text),
                                  warm_up=_warm_up, on_progress=self._on_progress,
                                  progress_period=PROGRESS_PERIOD)
        self._worker.start()
        settings = self._settings
        self.get_logger().info(
            f'ready: arm L = {settings.arm.link_lengths.tolist()} m, joints '
            f'{list(settings.joint_names)}, clearance {settings.clearance:g} m, frame '
            f'{settings.frame_id!r}, preset {settings.preset!r}, max_planning_time '
            f'{settings.max_planning_time:g} s, auto_plan {settings.auto_plan}')

    # --- parameters ---------------------------------------------------------------------------

    @property
    def settings(self) -> PlannerSettings:
        """The validated parameters in force."""
        with self._lock:
            return self._settings

    @property
    def planning(self) -> bool:
        """True while the worker thread runs a plan."""
        return self._worker is not None and self._worker.running is not None

    def _parameter_values(self) -> dict[str, Any]:
        return parameter_values(self, PLANNER_PARAMETERS)

    def _on_set_parameters(self, parameters: list[Parameter]) -> SetParametersResult:
        values = self._parameter_values()
        values.update({p.name: p.value for p in parameters if p.name in values})
        try:
            PlannerSettings.from_values(values)
        except ValueError as exc:
            self.get_logger().warning(f'parameter change refused: {exc}')
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _after_set_parameters(self, parameters: list[Parameter]) -> None:
        settings = PlannerSettings.from_values(self._parameter_values())
        with self._lock:
            self._settings = settings
        changed = ', '.join(f'{p.name}={p.value!r}' for p in parameters)
        self.get_logger().info(f'parameters changed, used from the next request: {changed}')

    # --- inputs -------------------------------------------------------------------------------

    def _on_start_pose(self, msg: PoseStamped) -> None:
        with self._lock:
            self._start_pose, self._start_pose_fresh = msg, True

    def _on_target_pose(self, msg: PoseStamped) -> None:
        with self._lock:
            self._target_pose = msg
            auto_plan = self._settings.auto_plan
        if auto_plan:
            self._handle('auto_plan', self._latest_inputs, wait=False)

    def _on_obstacles(self, msg: PoseArray) -> None:
        with self._lock:
            self._obstacles = msg
        self.get_logger().debug(f'{len(msg.poses)} obstacle(s) received')

    def _on_joint_state(self, msg: JointState) -> None:
        with self._lock:
            self._joint_state = msg

    # --- services -----------------------------------------------------------------------------

    def _on_plan(self, request: GetPlan.Request, response: GetPlan.Response
                 ) -> GetPlan.Response:
        """Plan from ``start`` (the arm's state when its frame_id is empty) to ``goal``."""
        stamp = request.goal.header.stamp

        def inputs(settings: PlannerSettings, info: dict[str, Any]) -> None:
            info['target'] = self._pose_xy(request.goal, 'goal', settings)
            if request.start.header.frame_id.strip():
                info['start'] = self._pose_xy(request.start, 'start', settings)
                info['start_source'] = 'request'
            else:
                self._current_start(settings, info)
            info['obstacles'] = self._obstacle_points(settings)

        _, result = self._handle('plan', inputs, request_stamp=stamp)
        settings = self.settings
        now = self.get_clock().now().to_msg()
        if result.outcome is Outcome.SUCCEEDED:
            response.plan = conversions.ee_path_to_path(result.ee_path, settings.frame_id, now,
                                                        result.joint_path.sum(axis=1))
        else:
            response.plan = conversions.ee_path_to_path(np.zeros((0, 2)), settings.frame_id,
                                                        now)
        return response

    def _on_plan_latest(self, request: Trigger.Request, response: Trigger.Response
                        ) -> Trigger.Response:
        """Plan from the latest start (or the arm's state) to the latest target."""
        number, result = self._handle('plan_latest', self._latest_inputs)
        response.success = result.outcome is Outcome.SUCCEEDED
        response.message = f'{summary(result)} [request {number}]'
        return response

    def _on_watchdog(self) -> None:
        job = self._worker.enforce_deadline(WATCHDOG_GRACE)
        if job is not None:
            self.get_logger().warning(
                f'request {job.number}: still planning {WATCHDOG_GRACE:g} s past '
                f'max_planning_time {job.request.config.max_planning_time:g} s: cancelled by '
                f'the watchdog')

    # --- requests -----------------------------------------------------------------------------

    def _latest_inputs(self, settings: PlannerSettings, info: dict[str, Any]) -> None:
        with self._lock:
            start, fresh, target = self._start_pose, self._start_pose_fresh, self._target_pose
            have_state = self._joint_state is not None
        if target is None:
            raise RequestRefused(Outcome.INVALID_INPUT,
                                 'no target: nothing has been received on target_pose')
        info['target'] = self._pose_xy(target, 'target_pose', settings)
        # A start pose is used until a plan from it succeeds: the arm then moves away from it,
        # so later plans start from the arm's joint state (or again from it, with no arm).
        if start is not None and (fresh or not have_state):
            info['start'] = self._pose_xy(start, 'start_pose', settings)
            info['start_source'] = 'start_pose'
            info['start_msg'] = start
        else:
            self._current_start(settings, info)
        info['obstacles'] = self._obstacle_points(settings)

    def _pose_xy(self, msg: PoseStamped, what: str, settings: PlannerSettings) -> np.ndarray:
        frame = msg.header.frame_id.strip().lstrip('/')
        if frame and frame != settings.frame_id:
            raise RequestRefused(Outcome.INVALID_INPUT,
                                 f'{what} is in frame {frame!r} but the planner plans in '
                                 f'{settings.frame_id!r} (there is no tf lookup: send poses '
                                 f'in the planning frame)')
        try:
            return conversions.pose_to_xy(msg.pose, what)
        except ValueError as exc:
            raise RequestRefused(Outcome.INVALID_INPUT, str(exc)) from None

    def _current_start(self, settings: PlannerSettings, info: dict[str, Any]) -> None:
        info['start_source'] = 'joint_states'
        with self._lock:
            msg = self._joint_state
        if msg is None:
            raise RequestRefused(Outcome.INVALID_INPUT,
                                 'no start: no start pose was given (an empty frame_id means '
                                 "the arm's current state) and no joint_states message has "
                                 'been received')
        try:
            q, _ = conversions.joint_state_positions(msg, settings.joint_names)
        except ValueError as exc:
            raise RequestRefused(Outcome.INVALID_INPUT,
                                 f'the latest joint_states cannot be used: {exc}') from None
        arm = settings.arm
        xy = arm.forward(q)
        info['start'] = xy
        q_back = arm.inverse(xy)
        if not arm.within_limits(q) or not np.all(np.abs(q_back - q) <= JOINT_STATE_TOLERANCE):
            raise RequestRefused(Outcome.START_UNREACHABLE,
                                 f"the arm's current joint state "
                                 f'{np.degrees(q).round(2).tolist()} deg is outside the joint '
                                 f'limits or not on the elbow-{arm.elbow} branch the planner '
                                 f'uses')

    def _obstacle_points(self, settings: PlannerSettings) -> np.ndarray:
        with self._lock:
            msg = self._obstacles
        if msg is None:
            return np.zeros((0, 2))
        frame = msg.header.frame_id.strip().lstrip('/')
        if frame and frame != settings.frame_id:
            raise RequestRefused(Outcome.INVALID_INPUT,
                                 f'the obstacles are in frame {frame!r} but the planner plans '
                                 f'in {settings.frame_id!r} (there is no tf lookup)')
        try:
            return conversions.pose_array_to_points(msg)
        except ValueError as exc:
            raise RequestRefused(Outcome.INVALID_INPUT, f'obstacles: {exc}') from None

    def _handle(self, source: str,
                inputs: Callable[[PlannerSettings, dict[str, Any]], None], *,
                wait: bool = True, request_stamp: Any = None) -> tuple[int, PlanResult]:
        """
        Validate a request, plan it in the worker and (if ``wait``) wait for the result.

        :param source: the service or trigger (``plan``, ``plan_latest``, ``auto_plan``).
        :param inputs: fills ``info`` with ``start``, ``start_source``, ``target`` and
            ``obstacles``; raises :class:`RequestRefused`.
        :return: the request's number and its result (for ``wait=False`` and an accepted
            request: None, the result being reported by the worker).
        """
        settings = self.settings
        number = self._worker.next_number()
        info: dict[str, Any] = {'source': source, 'settings': settings,
                                'request_stamp': request_stamp}
        try:
            inputs(settings, info)
            problem = settings.problem(info['start'], info['target'], info['obstacles'])
            for which in ('start', 'target'):
                outcome, reason, _ = check_endpoint(problem.arm, problem.scene, info[which],
                                                    which)
                if outcome is not Outcome.SUCCEEDED:
                    raise RequestRefused(outcome, reason)
        except RequestRefused as refusal:
            return number, self._refuse(number, info, refusal.outcome, refusal.reason)
        except ValueError as exc:
            return number, self._refuse(number, info, Outcome.INVALID_INPUT, str(exc))
        except Exception as exc:  # noqa: BLE001 - the service must answer whatever happens
            self.get_logger().error(f'request {number}: unexpected error: {exc!r}')
            return number, self._refuse(number, info, Outcome.INVALID_INPUT,
                                        f'the request could not be read: {exc}')
        job = self._worker.submit(PlanRequest(problem, settings.ga, info), number)
        return number, (self._wait(job) if wait else None)

    def _wait(self, job: PlanJob) -> PlanResult:
        budget = job.request.config.max_planning_time + ANSWER_GRACE
        result = job.wait(budget)
        if result is not None:
            return result
        job.cancel(CancelReason.TIMEOUT)
        if not job.abandon():
            return job.wait()
        result = PlanResult(Outcome.TIMED_OUT,
                            f'no answer from the planning thread within {budget:g} s '
                            f'(max_planning_time + {ANSWER_GRACE:g} s); its late result will '
                            f'be discarded')
        self._report(job.number, job.request.info, result)
        self._publish_markers(job, result)
        return result

    def _refuse(self, number: int, info: dict[str, Any], outcome: Outcome,
                reason: str) -> PlanResult:
        result = PlanResult(outcome, reason)
        self._report(number, info, result)
        return result

    def _on_plan_finished(self, job: PlanJob) -> None:
        """Publish a successful plan and report every result (called in the worker thread)."""
        result, info = job.result, job.request.info
        if job.abandoned:
            self.get_logger().warning(f'request {job.number}: {result.outcome.name} came too '
                                      f'late, its caller was answered TIMED_OUT: discarded')
            return
        if result.outcome is Outcome.SUCCEEDED and result.trajectory is not None:
            self._publish_plan(job.number, info, result)
        self._report(job.number, info, result)
        self._publish_markers(job, result)

    def _on_progress(self, job: PlanJob, progress: Progress) -> None:
        """Publish where the running plan stands (worker thread, a few times a second)."""
        info, config = job.request.info, job.request.config
        stamp = info.get('request_stamp')
        values = {
            'state': 'planning',
            'request': str(job.number),
            'source': info['source'],
            'request_stamp': '' if stamp is None else f'{stamp.sec}.{stamp.nanosec:09d}',
            'generation': str(progress.generation),
            'max_generations': str(config.generations),
            'best_cost_deg': f'{math.degrees(progress.best_cost):.4f}',
            'feasible': str(progress.feasible).lower(),
            'elapsed_s': f'{progress.elapsed_s:.4f}',
            'max_planning_time_s': f'{config.max_planning_time:g}',
        }
        self._publish_diagnostics(DiagnosticStatus.OK,
                                  progress_message(progress, config.generations), values)

    def _publish_diagnostics(self, level: bytes, message: str, values: dict[str, str]) -> None:
        status = DiagnosticStatus(level=level, name=f'{self.get_name()}: planning',
                                  message=message, hardware_id=self.get_fully_qualified_name(),
                                  values=[KeyValue(key=k, value=v) for k, v in values.items()])
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self._diagnostics_publisher.publish(msg)

    def _publish_markers(self, job: PlanJob, result: PlanResult) -> None:
        """Publish the picture of a request that reached planning, unless a newer one's is up."""
        settings: PlannerSettings = job.request.info['settings']
        try:
            msg = markers.plan_markers(job.request.problem, result, settings.frame_id,
                                       f'request {job.number}')
        except Exception as exc:  # noqa: BLE001 - a picture must not cost the caller an answer
            self.get_logger().error(f'request {job.number}: the markers failed: {exc!r}')
            return
        with self._markers_lock:
            if job.number < self._markers_number:
                return
            self._markers_number = job.number
            self._markers_publisher.publish(msg)

    def _publish_plan(self, number: int, info: dict[str, Any], result: PlanResult) -> None:
        settings: PlannerSettings = info['settings']
        with self._lock:
            if info.get('start_msg') is not None and self._start_pose is info['start_msg']:
                self._start_pose_fresh = False
            state = self._joint_state
        if state is not None and info['start_source'] != 'joint_states':
            try:
                q, _ = conversions.joint_state_positions(state, settings.joint_names)
                offset = float(np.max(np.abs(q - result.joint_path[0])))
                if offset > START_WARNING_TOLERANCE:
                    self.get_logger().warning(
                        f'request {number}: the trajectory starts {offset:.3f} rad from the '
                        f"arm's current state; a controller may refuse it")
            except ValueError:
                pass
        msg = conversions.trajectory_to_msg(result.trajectory, settings.joint_names,
                                            settings.frame_id)
        self._trajectory_publisher.publish(msg)
        self._path_publisher.publish(conversions.ee_path_to_path(
            result.ee_path, settings.frame_id, self.get_clock().now().to_msg(),
            result.joint_path.sum(axis=1)))

    def _report(self, number: int, info: dict[str, Any], result: PlanResult) -> None:
        """Log the request in one line and publish its status."""
        obstacles = info.get('obstacles')
        count = '?' if obstacles is None else str(len(obstacles))
        line = (f'request {number} ({info["source"]}): start {_xy_text(info.get("start"))} '
                f'from {info.get("start_source", "?")}, target {_xy_text(info.get("target"))}, '
                f'{count} obstacle(s) -> {summary(result)}')
        if result.outcome is not Outcome.SUCCEEDED:
            line += f' [{result.plan_time_s:.3f} s, {result.generations} generations]'
        if result.outcome is Outcome.SUCCEEDED:
            self.get_logger().info(line)
        else:
            self.get_logger().warning(line)
        status = self._status(number, info, result, count)
        self._status_publisher.publish(status)
        self._publish_diagnostics(status.level, status.message,
                                  {'state': 'done', 'feasible': str(result.feasible).lower(),
                                   **{kv.key: kv.value for kv in status.values}})

    def _status(self, number: int, info: dict[str, Any], result: PlanResult,
                obstacle_count: str) -> DiagnosticStatus:
        level = status_level(result)
        stamp = info.get('request_stamp')
        trajectory = result.trajectory
        values = {
            'request': str(number),
            'source': info['source'],
            'request_stamp': '' if stamp is None else f'{stamp.sec}.{stamp.nanosec:09d}',
            'outcome': result.outcome.name,
            'reason': result.reason,
            'note': result.note,
            'cost_rad': f'{result.cost:.6f}',
            'cost_deg': f'{result.cost_deg:.4f}',
            'plan_time_s': f'{result.plan_time_s:.4f}',
            'generations': str(result.generations),
            'evaluations': str(result.evaluations),
            'seed': '' if result.seed is None else str(result.seed),
            'start': _xy_text(info.get('start')),
            'start_source': info.get('start_source', ''),
            'target': _xy_text(info.get('target')),
            'obstacles': obstacle_count,
            'trajectory_points': '0' if trajectory is None else str(len(trajectory.t)),
            'trajectory_duration_s': '0' if trajectory is None else f'{trajectory.duration:.4f}',
        }
        return DiagnosticStatus(level=level, name=f'{self.get_name()}: plan',
                                message=summary(result),
                                values=[KeyValue(key=k, value=v) for k, v in values.items()])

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
