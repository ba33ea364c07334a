"""
What the planner node publishes, with the QoS of each, in one place.

- ``joint_trajectory`` (trajectory_msgs/JointTrajectory, reliable, volatile: a late joiner never
  replays an old plan) and ``planned_path`` (nav_msgs/Path, latched): a successful plan;
- ``plan_status`` (diagnostic_msgs/DiagnosticStatus, latched): every request's outcome
  (:mod:`trajga_ros.ros.planner.status`);
- ``/diagnostics`` (diagnostic_msgs/DiagnosticArray, reliable, volatile like
  diagnostic_updater's): progress while planning, the outcome after, and a heartbeat every
  :data:`HEARTBEAT_PERIOD` seconds between requests (level OK, ``idle, last request 3:
  SUCCEEDED``, with the last outcome and where the geometry comes from), so that an aggregator
  does not mark an idle planner stale. The heartbeat is quiet while a request runs (from its
  first progress status to its outcome, or while the node's ``busy`` says so) and for a period
  after any other status. Every status is named after the node's fully qualified name
  (``/arm1/trajga_planner: planning``): the topic is absolute, as diagnostic_updater's is
  (diagnostic_aggregator and rqt_robot_monitor listen on ``/diagnostics`` whatever the
  namespace of the node; it can still be remapped), so the name tells the planners apart;
- ``planner_markers`` (visualization_msgs/MarkerArray, latched): the picture of every request
  that reached planning (:mod:`trajga_ros.ros.planner.markers`); the newest request's picture wins.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
import threading
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Path
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node
from trajectory_msgs.msg import JointTrajectory
from trajga_ros.planning import PlanResult
from trajga_ros.ros.messages import cdr, cdr_check, conversions
from trajga_ros.ros.planner import markers, status
from trajga_ros.ros.requests.progress import Progress
from trajga_ros.ros.requests.request import Request
from trajga_ros.ros.support.node_support import LATCHED_QOS, RELIABLE_QOS
from visualization_msgs.msg import MarkerArray

#: The diagnostics bus: absolute, where diagnostic_aggregator listens (see the module docstring).
DIAGNOSTICS_TOPIC = '/diagnostics'
#: A command: reliable, and volatile so that a late joiner never replays an old plan.
COMMAND_QOS = RELIABLE_QOS
#: Diagnostics: reliable and volatile like diagnostic_updater's (the aggregator subscribes so).
DIAGNOSTICS_QOS = RELIABLE_QOS
#: Period (s) of the heartbeat between requests: diagnostic_updater's default rate, 1 Hz.
HEARTBEAT_PERIOD = 1.0


class PlannerPublishers:
    """
    The planner node's publishers, and the messages they send.

    :param node: the node that owns the publishers and the heartbeat's timer (its fully
        qualified name names the statuses; its ``settings``, when it has them, give the
        heartbeat's ``geometry_source``).
    :param busy: returns True while the node works on a request the publishers cannot see
        (e.g. an execution being followed): the heartbeat stays quiet then. None: only the
        statuses sent here tell (progress until the outcome).
    :param clock: the monotonic clock (s) of the heartbeat's quiet period.
    """

    def __init__(self, node: Node, *, busy: Callable[[], bool] | None = None,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._node = node
        self._name = node.get_fully_qualified_name()
        self._trajectory = node.create_publisher(JointTrajectory, 'joint_trajectory',
                                                 COMMAND_QOS)
        self._path = node.create_publisher(Path, 'planned_path', LATCHED_QOS)
        self._status = node.create_publisher(DiagnosticStatus, 'plan_status', LATCHED_QOS)
        self._markers = node.create_publisher(MarkerArray, 'planner_markers', LATCHED_QOS)
        self._diagnostics = node.create_publisher(DiagnosticArray, DIAGNOSTICS_TOPIC,
                                                  DIAGNOSTICS_QOS)
        # The markers of the newest request win: a job replaced before it started is finished
        # in the submitter's thread, which may come after the newer job has published.
        self._markers_lock = threading.Lock()
        self._markers_number = 0
        # The heartbeat: what the last request ended with, and whether one is running.
        self._busy = busy
        self._clock = clock
        self._beat_lock = threading.Lock()
        self._running: set[int] = set()
        self._answered: deque[int] = deque(maxlen=32)
        self._last: tuple[int, str] | None = None
        self._last_sent = -float('inf')
        self.heartbeat_timer = node.create_timer(HEARTBEAT_PERIOD, self.publish_heartbeat,
                                                 callback_group=MutuallyExclusiveCallbackGroup())
        # The trajectory and the path go out as CDR bytes written from the arrays (2 and 3 ms
        # less than messages of 161 points), once the middleware is seen to read them right.
        self._raw_trajectory = cdr_check.serialisation_matches()

    def publish_plan(self, request: Request, result: PlanResult) -> None:
        """Send a successful plan: the trajectory command and the end-effector path."""
        settings = request.settings
        self._trajectory.publish(conversions.trajectory_to_msg(
            result.trajectory, request.joint_names, settings.frame_id,
            serialized=self._raw_trajectory))
        if request.chain is not None:  # 3-D, with the tip's orientations
            stamp = self._node.get_clock().now().to_msg()
            self._path.publish(cdr.poses_to_cdr(request.tip_poses(result), settings.frame_id,
                                                stamp) if self._raw_trajectory
                               else request.tip_path(result, stamp))
            return
        encode = cdr.path_to_cdr if self._raw_trajectory else conversions.ee_path_to_path
        self._path.publish(encode(result.ee_path, settings.frame_id,
                                  self._node.get_clock().now().to_msg(),
                                  result.joint_path.sum(axis=1)))

    def publish_result(self, request: Request, result: PlanResult) -> None:
        """Send a finished request's ``plan_status``, then its final ``/diagnostics`` status."""
        msg = status.plan_status(self._name, request, result)
        self._status.publish(msg)
        with self._beat_lock:
            self._running.discard(request.number)
            self._answered.append(request.number)
            self._last = (request.number, result.outcome.name)
        self._publish_diagnostics(msg.level, msg.message, status.done_values(msg, result))

    def publish_progress(self, request: Request, progress: Progress) -> None:
        """Send where a running plan stands on ``/diagnostics`` (level OK)."""
        with self._beat_lock:
            if request.number not in self._answered:  # not a late report of an answered one
                self._running.add(request.number)
        self._publish_diagnostics(DiagnosticStatus.OK,
                                  status.progress_message(progress, request.config.generations),
                                  status.progress_values(request, progress))

    def publish_markers(self, request: Request, result: PlanResult) -> None:
        """Send the picture of a request that reached planning, unless a newer one's is up."""
        msg = markers.plan_markers(request.problem, result, request.settings.frame_id,
                                   f'request {request.number}')
        with self._markers_lock:
            if request.number < self._markers_number:
                return
            self._markers_number = request.number
            self._markers.publish(msg)

    def publish_heartbeat(self) -> bool:
        """
        Send the idle status on ``/diagnostics``, unless a request runs or a status is recent.

        Called by the heartbeat's timer every :data:`HEARTBEAT_PERIOD` seconds.

        :return: True when it was sent.
        """
        with self._beat_lock:
            quiet = (self._running or self._clock() - self._last_sent < HEARTBEAT_PERIOD * 0.9
                     or (self._busy is not None and self._busy()))
            last = self._last
        if quiet:
            return False
        settings = getattr(self._node, 'settings', None)
        source = getattr(settings, 'geometry_source', '')
        number, outcome = last if last is not None else (None, '')
        self._publish_diagnostics(DiagnosticStatus.OK, status.heartbeat_message(number, outcome),
                                  status.heartbeat_values(number, outcome, source,
                                                          getattr(self._node, 'arm_summary', '')))
        return True

    def _publish_diagnostics(self, level: bytes, message: str, values: dict[str, str]) -> None:
        msg = DiagnosticArray(status=[status.diagnostic_status(
            status.status_name(self._name, status.PLANNING_TASK), level, message, values,
            self._name)])
        msg.header.stamp = self._node.get_clock().now().to_msg()
        with self._beat_lock:
            self._last_sent = self._clock()
        self._diagnostics.publish(msg)
