"""
The load script's side of the ROS graph: an inputs node, client nodes, one executor thread.

:class:`LoadGraph` publishes the planner's inputs (start, target, obstacles), sends service
calls from several client nodes at once, and records every request's outcome and reason from
``plan_status`` and ``/diagnostics`` by the GetPlan goal's stamp, so that a failed GetPlan call
(whose response has no message field) gets its reason. Used by
:func:`benchmarks.load.run.run_load`; its own context, initialised here and shut down in
:meth:`LoadGraph.close`.
"""

from __future__ import annotations

from collections.abc import Callable
import threading
import time
from typing import Any

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseArray, PoseStamped
from nav_msgs.srv import GetPlan
from numpy.typing import ArrayLike
import rclpy
from rclpy.context import Context
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.support.executor import ThreadedExecutor

#: plan_status is latched; a deep queue keeps every request's status in a burst.
STATUS_QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: The planning frame of the load's poses.
FRAME = 'base_link'


class LoadGraph:
    """
    The load's nodes in a context of their own, spun by one multi-threaded executor.

    :param clients: client nodes, each with a ``plan`` and a ``plan_latest`` client.
    """

    def __init__(self, clients: int) -> None:
        self.context = Context()
        rclpy.init(args=[], context=self.context)
        self._executor = ThreadedExecutor(2 * clients + 2, context=self.context)
        self._spinner = threading.Thread(target=self._executor.spin, name='load_executor',
                                         daemon=True)
        self._reasons: dict[str, tuple[str, str]] = {}
        self._lock = threading.Lock()
        self._nodes: list[Node] = []
        try:
            inputs = self._node('load_inputs')
            inputs.create_subscription(DiagnosticStatus, 'plan_status', self._record,
                                       STATUS_QOS)
            inputs.create_subscription(
                DiagnosticArray, '/diagnostics',
                lambda msg: [self._record(status) for status in msg.status], 1000)
            self.target_publisher = inputs.create_publisher(PoseStamped, 'target_pose', 10)
            self.start_publisher = inputs.create_publisher(PoseStamped, 'start_pose', 10)
            self.obstacle_publisher = inputs.create_publisher(PoseArray, 'obstacles', 10)
            self._services = [(node.create_client(GetPlan, 'plan'),
                               node.create_client(Trigger, 'plan_latest'))
                              for node in [self._node(f'load_client_{i}')
                                           for i in range(clients)]]
        except BaseException:
            self.close()
            raise
        self._spinner.start()

    @staticmethod
    def stamp(number: int) -> Time:
        """Return the goal stamp of call ``number`` (from 1): unique, it finds its status."""
        return conversions.time_from_nanoseconds(number * 1000)

    @staticmethod
    def wait(future: Any, timeout: float) -> bool:
        """Wait up to ``timeout`` (s) for a service call's answer; tell whether it came."""
        answer = threading.Event()
        future.add_done_callback(lambda _: answer.set())
        return answer.wait(max(0.0, timeout))

    def _node(self, name: str) -> Node:
        node = Node(name, context=self.context)
        self._nodes.append(node)
        self._executor.add_node(node)
        return node

    def _record(self, status: DiagnosticStatus) -> None:
        values = {kv.key: kv.value for kv in status.values}
        if values.get('request_stamp') and values.get('outcome'):
            with self._lock:
                self._reasons[values['request_stamp']] = (values['outcome'], values['reason'])

    def wait_ready(self, deadline: float, alive: Callable[[], bool]) -> str:
        """
        Wait for the planner's services and subscriptions, until ``deadline`` (monotonic, s).

        :param alive: tells whether the planner process still runs.
        :return: what is missing, or '' when everything is there.
        """
        for plan_client, latest_client in self._services:
            for client in (plan_client, latest_client):
                if not client.wait_for_service(timeout_sec=max(1.0,
                                                               deadline - time.monotonic())):
                    return f'no service {client.srv_name}'
        for publisher in (self.target_publisher, self.start_publisher,
                          self.obstacle_publisher):
            while publisher.get_subscription_count() < 1:
                if time.monotonic() > deadline or not alive():
                    return f'nobody subscribes {publisher.topic_name}'
                time.sleep(0.01)
        return ''

    def publish_pose(self, publisher: Any, xy: ArrayLike) -> None:
        """Publish an end-effector position (m) on ``start_pose`` or ``target_pose``."""
        publisher.publish(conversions.pose_stamped(xy, FRAME))

    def publish_obstacles(self, points: ArrayLike) -> None:
        """Publish point obstacles (m), shape ``(n, 2)``."""
        self.obstacle_publisher.publish(conversions.points_to_pose_array(points, FRAME))

    def call_plan(self, client: int, start: ArrayLike, goal: ArrayLike, stamp: Time) -> Any:
        """Call ``plan`` (GetPlan) from client node ``client``; return the future."""
        request = GetPlan.Request()
        request.goal = conversions.pose_stamped(goal, FRAME, stamp)
        request.start = conversions.pose_stamped(start, FRAME)
        return self._services[client][0].call_async(request)

    def call_latest(self, client: int) -> Any:
        """Call ``plan_latest`` (Trigger) from client node ``client``; return the future."""
        return self._services[client][1].call_async(Trigger.Request())

    def reason(self, stamp: Time, timeout: float) -> tuple[str, str] | None:
        """
        Wait up to ``timeout`` (s) for the outcome of the GetPlan call stamped ``stamp``.

        :return: ``(outcome name, reason)`` from its status, or None when none came.
        """
        key = f'{stamp.sec}.{stamp.nanosec:09d}'
        limit = time.monotonic() + timeout
        while True:
            with self._lock:
                found = self._reasons.get(key)
            if found or time.monotonic() > limit:
                return found
            time.sleep(0.005)

    def close(self) -> None:
        """Stop the executor, destroy the nodes and shut the context down."""
        self._executor.shutdown()
        if self._spinner.is_alive():
            self._spinner.join(10.0)
        for node in self._nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=self.context)
