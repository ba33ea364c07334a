"""
The ROS test graph: nodes of one context spun in a thread, and a test client node.

:class:`RosGraph` holds the nodes of one context in the planner's multi-threaded executor, spun
in a thread and joined on :meth:`RosGraph.close`; :class:`TestClient` publishes the planner's
inputs, calls its services and action, and records what the nodes publish. The fixtures that
build them are in ``test/ros/conftest.py``; only the tests under ``test/ros`` import this.
"""

from __future__ import annotations

from collections.abc import Callable
import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseArray, PoseStamped
from nav_msgs.msg import Path as PathMsg
from nav_msgs.srv import GetPlan
import numpy as np
from rclpy.action import ActionClient
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from trajga_interfaces.action import PlanTrajectory
from trajga_interfaces.srv import ComputeTrajectory
from trajga_ros.io.paths import config_path
from trajga_ros.ros.fake_arm.fake_arm_node import FakeArmNode
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.planner.planner_node import EXECUTOR_THREADS, PlannerNode
from trajga_ros.ros.support.executor import ThreadedExecutor
from visualization_msgs.msg import MarkerArray

from support.typed_goals import GoalRecord
from support.waiting import WAIT, wait_for

#: The planner's input topics, by the field of its latest inputs that keeps their last message.
PLANNER_INPUTS = {'obstacles': 'obstacles', 'start_pose': 'start_pose',
                  'target_pose': 'target_pose', 'joint_states': 'joint_state'}
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


def check_trajectory_is_acceptable(msg: JointTrajectory, q_start: Any) -> None:
    """Check what joint_trajectory_controller and MoveIt check of a trajectory."""
    assert list(msg.joint_names) == ['joint1', 'joint2']
    assert msg.header.frame_id == 'base_link'
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, 0)
    times = np.array([conversions.seconds_from_duration(p.time_from_start) for p in msg.points])
    assert times[0] == 0.0 and np.all(np.diff(times) > 0)
    for point in msg.points:
        assert len(point.positions) == len(point.velocities) == len(point.accelerations) == 2
        assert np.all(np.isfinite(point.positions))
    assert list(msg.points[-1].velocities) == [0.0, 0.0]
    assert np.max(np.abs(np.array(msg.points[0].positions) - q_start)) <= 0.01


def config_file(name: str) -> str:
    return str(config_path(name))


class RosGraph:
    """Nodes of one context in a multi-threaded executor spun in a thread."""

    def __init__(self, context: Context) -> None:
        self.context = context
        # The planner's executor, with as many threads: its service callbacks wait for plans.
        self.executor = ThreadedExecutor(EXECUTOR_THREADS, context=context)
        self.nodes: list[Any] = []
        self.thread = threading.Thread(target=self.executor.spin, name='test_executor',
                                       daemon=True)
        self.thread.start()

    def add(self, node: Any) -> Any:
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def planner(self, **overrides: Any) -> PlannerNode:
        return self.add(PlannerNode(context=self.context,
                                    parameter_overrides=parameters(**overrides)))

    def fake_arm(self, **overrides: Any) -> FakeArmNode:
        return self.add(FakeArmNode(context=self.context,
                                    parameter_overrides=parameters(**overrides)))

    def client(self, name: str = 'test_client') -> 'TestClient':
        return self.add(TestClient(name, context=self.context, graph_nodes=lambda: self.nodes))

    def close(self) -> None:
        for node in self.nodes:
            if hasattr(node, 'stop_planning'):
                node.stop_planning()  # wakes service callbacks waiting for a plan
        self.executor.shutdown()
        self.thread.join(WAIT)
        assert not self.thread.is_alive(), 'the executor thread did not end'
        for node in reversed(self.nodes):
            node.destroy_node()


def parameters(**values: Any) -> list[Parameter]:
    return [Parameter(name, value=value) for name, value in values.items()]


class TestClient(Node):
    """A test node: publishes the planner's inputs, calls its services, records outputs."""

    __test__ = False  # a helper, not a test class

    def __init__(self, name: str, context: Any,
                 graph_nodes: Callable[[], list[Any]] = list) -> None:
        super().__init__(name, context=context)
        #: The nodes of the graph this client is in (the planners whose inputs it waits for).
        self.graph_nodes = graph_nodes
        self.lock = threading.Lock()
        self.joint_states: list[tuple[float, JointState]] = []
        self.trajectories: list[JointTrajectory] = []
        self.statuses: list[DiagnosticStatus] = []
        self.paths: list[PathMsg] = []
        self.markers: list[MarkerArray] = []
        self.diagnostics: list[DiagnosticStatus] = []  # of every DiagnosticArray, in order
        self.obstacles_publisher = self.create_publisher(PoseArray, 'obstacles', 10)
        self.start_publisher = self.create_publisher(PoseStamped, 'start_pose', 10)
        self.target_publisher = self.create_publisher(PoseStamped, 'target_pose', 10)
        self.trajectory_publisher = self.create_publisher(JointTrajectory, 'joint_trajectory',
                                                          10)
        self.create_subscription(JointState, 'joint_states', self._record_state, 100)
        self.create_subscription(JointTrajectory, 'joint_trajectory',
                                 self._record(self.trajectories), 10)
        self.create_subscription(DiagnosticStatus, 'plan_status', self._record(self.statuses),
                                 LATCHED)
        self.create_subscription(PathMsg, 'planned_path', self._record(self.paths), LATCHED)
        self.create_subscription(MarkerArray, 'planner_markers', self._record(self.markers),
                                 LATCHED)
        self.create_subscription(DiagnosticArray, '/diagnostics', self._record_diagnostics, 100)
        self.plan_client = self.create_client(GetPlan, 'plan')
        self.latest_client = self.create_client(Trigger, 'plan_latest')
        self.compute_client = self.create_client(ComputeTrajectory, 'compute_trajectory')
        self.plan_action = ActionClient(self, PlanTrajectory, 'plan_trajectory')

    def _record(self, into: list[Any]) -> Callable[[Any], None]:
        def record(msg: Any) -> None:
            with self.lock:
                into.append(msg)
        return record

    def _record_diagnostics(self, msg: DiagnosticArray) -> None:
        with self.lock:
            self.diagnostics.extend(msg.status)

    def _record_state(self, msg: JointState) -> None:
        with self.lock:
            self.joint_states.append((time.monotonic(), msg))

    def publish(self, publisher: Any, msg: Any, subscribers: int = 1) -> None:
        """
        Publish once the subscribers are matched, and wait until they have the message.

        A planner of this graph that subscribes the topic (one of its inputs) has it when its
        latest inputs hold it (``robot_description``: when it read it); a fake arm of this graph
        has a trajectory when it accepted or refused it; any other subscriber has the message
        when it acknowledged it (reliable QoS: it is in the subscriber's queue). Bounded by
        :data:`WAIT` each.
        """
        topic = publisher.topic_name
        assert wait_for(lambda: publisher.get_subscription_count() >= subscribers), \
            f'no subscriber on {topic}'
        namespace, _, name = topic.rpartition('/')
        nodes = [node for node in self.graph_nodes()
                 if node.get_namespace().rstrip('/') == namespace]
        planners = [node for node in nodes if isinstance(node, PlannerNode)]
        arms = [node for node in nodes if isinstance(node, FakeArmNode)]
        handled = {arm: arm.accepted_count + arm.rejected_count for arm in arms}
        described = {planner: planner._robot_description.received for planner in planners}
        publisher.publish(msg)
        if name == 'joint_trajectory' and arms:
            assert wait_for(lambda: all(arm.accepted_count + arm.rejected_count > count
                                        for arm, count in handled.items())), \
                f'the fake arm did not take the trajectory on {topic}'
        elif name == 'robot_description' and planners:
            assert wait_for(lambda: all(planner._robot_description.received > count
                                        for planner, count in described.items())), \
                f'the planner did not take the message on {topic}'
        elif name in PLANNER_INPUTS and planners and not (name == 'joint_states' and arms):
            # (with an arm in the graph, its own states overwrite the latest one)
            # By repr, which is exact for floats and takes NaN for NaN (the bad inputs have some).
            field, sent = PLANNER_INPUTS[name], repr(msg)

            def stored(planner: PlannerNode) -> bool:
                return repr(getattr(planner._path.inputs.snapshot(), field)) == sent

            def delivered() -> bool:
                if all(stored(planner) for planner in planners):
                    return True
                if name == 'joint_states':  # best effort: sent again until it is there
                    publisher.publish(msg)
                return False
            assert wait_for(delivered, period=0.05), \
                f'the planner did not store the message on {topic}'
        else:
            assert publisher.wait_for_all_acked(Duration(seconds=WAIT)), \
                f'the message on {topic} was not acknowledged'

    def set_obstacles(self, points: Any, frame_id: str = 'base_link') -> None:
        self.publish(self.obstacles_publisher,
                     conversions.points_to_pose_array(points, frame_id))

    def call_async(self, client: Any, request: Any) -> Any:
        assert client.wait_for_service(timeout_sec=WAIT), f'no service {client.srv_name}'
        return client.call_async(request)

    def call(self, client: Any, request: Any, timeout: float = 30.0) -> Any:
        """Call a service and wait for the answer (the executor spins in its thread)."""
        return self.result(self.call_async(client, request), timeout)

    @staticmethod
    def result(future: Any, timeout: float = 30.0) -> Any:
        assert wait_for(future.done, timeout), 'no answer from the service'
        return future.result()

    def plan_request(self, goal: Any, start: Any = None,
                     frame_id: str = 'base_link') -> GetPlan.Request:
        """Build a GetPlan request; ``start=None`` plans from the arm's state (empty frame)."""
        request = GetPlan.Request()
        # A unique stamp, to find this request's plan_status.
        request.goal = conversions.pose_stamped(goal, frame_id, self.get_clock().now().to_msg())
        if start is not None:
            request.start = conversions.pose_stamped(start, frame_id)
        return request

    def plan(self, goal: Any, start: Any = None, frame_id: str = 'base_link',
             timeout: float = 30.0) -> tuple[PathMsg, dict[str, str]]:
        """Call ``plan``; return the path and the request's plan_status values."""
        request = self.plan_request(goal, start, frame_id)
        response = self.call(self.plan_client, request, timeout)
        return response.plan, self.status_for(request)

    def status_for(self, request: GetPlan.Request, timeout: float = WAIT) -> dict[str, str]:
        """Return the plan_status values of a GetPlan request, matched by its goal stamp."""
        stamp = request.goal.header.stamp
        key = f'{stamp.sec}.{stamp.nanosec:09d}'

        def find() -> dict[str, str] | None:
            with self.lock:
                for status in reversed(self.statuses):
                    values = {kv.key: kv.value for kv in status.values}
                    if values.get('request_stamp') == key:
                        return values
            return None
        values = wait_for(find, timeout)
        assert values, f'no plan_status for the request stamped {key}'
        return values

    def next_states(self, count: int = 1, timeout: float = WAIT) -> list[JointState]:
        """
        Wait for ``count`` joint states received after now; return them.

        Also the bound of a check that nothing happens: whatever a node sent before these
        states were published has had the time to arrive (the graph went on meanwhile).
        """
        with self.lock:
            since = len(self.joint_states)
        assert wait_for(lambda: len(self.joint_states) >= since + count, timeout), \
            f'fewer than {count} joint states in {timeout} s'
        with self.lock:
            return [msg for _, msg in self.joint_states[since:since + count]]

    def latest_state(self) -> JointState | None:
        with self.lock:
            return self.joint_states[-1][1] if self.joint_states else None

    # --- the typed interface ------------------------------------------------------------------

    def send_goal(self, goal: PlanTrajectory.Goal) -> 'GoalRecord':
        """Send a goal of plan_trajectory, wait for its acceptance, record its feedback."""
        assert self.plan_action.wait_for_server(timeout_sec=WAIT), 'no plan_trajectory server'
        return GoalRecord(self, goal)

    def compute(self, request: ComputeTrajectory.Request,
                timeout: float = 30.0) -> ComputeTrajectory.Response:
        """Call compute_trajectory and wait for the answer."""
        return self.call(self.compute_client, request, timeout)
