"""
What the planner node publishes, with the QoS of each, in one place.

- ``joint_trajectory`` (trajectory_msgs/JointTrajectory, reliable, volatile: a late joiner never
  replays an old plan) and ``planned_path`` (nav_msgs/Path, latched): a successful plan;
- ``plan_status`` (diagnostic_msgs/DiagnosticStatus, latched): every request's outcome
  (:mod:`trajga_ros.ros.status`);
- ``/diagnostics`` (diagnostic_msgs/DiagnosticArray, reliable, volatile like
  diagnostic_updater's): progress while planning, the outcome after. The name is absolute, as
  diagnostic_updater's is: diagnostic_aggregator and rqt_robot_monitor listen on
  ``/diagnostics`` whatever the namespace of the node; it can still be remapped;
- ``planner_markers`` (visualization_msgs/MarkerArray, latched): the picture of every request
  that reached planning (:mod:`trajga_ros.ros.markers`); the newest request's picture wins.
"""

from __future__ import annotations

import threading

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Path
from rclpy.node import Node
from trajectory_msgs.msg import JointTrajectory
from trajga_ros.planning import PlanResult
from trajga_ros.ros import conversions, markers, status
from trajga_ros.ros.node_support import LATCHED_QOS, RELIABLE_QOS
from trajga_ros.ros.progress import Progress
from trajga_ros.ros.request import Request
from visualization_msgs.msg import MarkerArray

#: The diagnostics bus: absolute, where diagnostic_aggregator listens (see the module docstring).
DIAGNOSTICS_TOPIC = '/diagnostics'
#: A command: reliable, and volatile so that a late joiner never replays an old plan.
COMMAND_QOS = RELIABLE_QOS
#: Diagnostics: reliable and volatile like diagnostic_updater's (the aggregator subscribes so).
DIAGNOSTICS_QOS = RELIABLE_QOS


class PlannerPublishers:
    """
    The planner node's publishers, and the messages they send.

    :param node: the node that owns the publishers (its name names the statuses).
    """

    def __init__(self, node: Node) -> None:
        self._node = node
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

    def publish_plan(self, request: Request, result: PlanResult) -> None:
        """Send a successful plan: the trajectory command and the end-effector path."""
        settings = request.settings
        self._trajectory.publish(conversions.trajectory_to_msg(
            result.trajectory, settings.joint_names, settings.frame_id))
        self._path.publish(conversions.ee_path_to_path(
            result.ee_path, settings.frame_id, self._node.get_clock().now().to_msg(),
            result.joint_path.sum(axis=1)))

    def publish_result(self, request: Request, result: PlanResult) -> None:
        """Send a finished request's ``plan_status``, then its final ``/diagnostics`` status."""
        msg = status.plan_status(self._node.get_name(), request, result)
        self._status.publish(msg)
        self._publish_diagnostics(msg.level, msg.message, status.done_values(msg, result))

    def publish_progress(self, request: Request, progress: Progress) -> None:
        """Send where a running plan stands on ``/diagnostics`` (level OK)."""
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

    def _publish_diagnostics(self, level: bytes, message: str, values: dict[str, str]) -> None:
        msg = DiagnosticArray(status=[status.diagnostic_status(
            f'{self._node.get_name()}: planning', level, message, values,
            self._node.get_fully_qualified_name())])
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._diagnostics.publish(msg)
