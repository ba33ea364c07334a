"""
The planner node's input topics: one subscription each, its QoS, and the latest message.

``start_pose``, ``target_pose`` and ``obstacles`` are subscribed reliable and volatile: a
default publisher (reliable, volatile) and a latched one (reliable, transient_local) both match
it without an "incompatible QoS" warning, and nothing is lost on the way. Only messages
published while the planner runs are received: a latched publisher's list from before the
planner started is not replayed to it (a volatile subscription asks for no history), so a
scene must be published again after a planner restart. One subscription per topic: the older
second, transient_local subscription on ``obstacles`` made every default publisher log an
incompatible-QoS warning. Start and target are never replayed either: an old target must not
trigger ``auto_plan`` after a restart. ``joint_states`` is subscribed best effort (rclpy's
sensor-data profile), which reliable drivers (joint_state_broadcaster) and best-effort sensor
publishers both match; its receive time is kept for the ``max_joint_state_age`` check.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import threading
import time

from geometry_msgs.msg import PoseArray, PoseStamped
from rclpy.callback_groups import CallbackGroup
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data, QoSProfile
from sensor_msgs.msg import JointState
from trajga_ros.ros.support.node_support import RELIABLE_QOS

#: start_pose, target_pose, obstacles: reliable, volatile (see the module docstring).
INPUT_QOS: QoSProfile = RELIABLE_QOS
#: joint_states: best effort, volatile, depth 5: any publisher matches.
JOINT_STATE_QOS: QoSProfile = qos_profile_sensor_data


@dataclass(frozen=True)
class Snapshot:
    """
    The latest message of every input topic (None: none received yet).

    :ivar joint_state_age: seconds since the latest joint state was received (None: none).
    """

    start_pose: PoseStamped | None
    start_pose_fresh: bool
    target_pose: PoseStamped | None
    obstacles: PoseArray | None
    joint_state: JointState | None
    joint_state_age: float | None = None


class LatestInputs:
    """
    The latest message of every subscribed topic, thread-safe.

    :param clock: the monotonic clock (s) that times the joint states' receipt (injectable).
    """

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self._clock = clock
        self._lock = threading.Lock()
        self._start_pose: PoseStamped | None = None
        self._start_pose_fresh = False
        self._target_pose: PoseStamped | None = None
        self._obstacles: PoseArray | None = None
        self._joint_state: JointState | None = None
        self._joint_state_received = 0.0

    def subscribe(self, node: Node, on_target_pose: Callable[[PoseStamped], None],
                  group: CallbackGroup,
                  on_joint_state: Callable[[JointState, float], None] | None = None,
                  on_obstacles: Callable[[PoseArray, float], None] | None = None) -> None:
        """
        Create the node's input subscriptions (one per topic), which store every message here.

        :param on_target_pose: also called with every new target, once it is stored.
        :param group: the callback group of the subscriptions.
        :param on_joint_state: also called with every joint state and its receive time (s,
            ``clock``), once it is stored (an execution being followed reads them).
        :param on_obstacles: also called with every obstacles message and its receive time (s,
            ``clock``), once it is stored (a replanning execution checks them).
        """
        def target(msg: PoseStamped) -> None:
            self.set_target_pose(msg)
            on_target_pose(msg)

        def joint_state(msg: JointState) -> None:
            received = self.set_joint_state(msg)
            if on_joint_state is not None:
                on_joint_state(msg, received)

        node.create_subscription(PoseStamped, 'start_pose', self.set_start_pose, INPUT_QOS,
                                 callback_group=group)
        node.create_subscription(PoseStamped, 'target_pose', target, INPUT_QOS,
                                 callback_group=group)

        def obstacles(msg: PoseArray) -> None:
            received = self._clock()
            self.set_obstacles(msg)
            if on_obstacles is not None:
                on_obstacles(msg, received)

        node.create_subscription(PoseArray, 'obstacles', obstacles, INPUT_QOS,
                                 callback_group=group)
        node.create_subscription(JointState, 'joint_states', joint_state, JOINT_STATE_QOS,
                                 callback_group=group)

    def set_start_pose(self, msg: PoseStamped) -> None:
        """Store a new start pose: it is used until a plan from it succeeds."""
        with self._lock:
            self._start_pose, self._start_pose_fresh = msg, True

    def set_target_pose(self, msg: PoseStamped) -> None:
        """Store a new target pose."""
        with self._lock:
            self._target_pose = msg

    def set_obstacles(self, msg: PoseArray) -> None:
        """Store a new obstacle list (it replaces the previous one)."""
        with self._lock:
            self._obstacles = msg

    def set_joint_state(self, msg: JointState) -> float:
        """Store the arm's latest joint state; return its receive time (s, ``clock``)."""
        received = self._clock()
        with self._lock:
            self._joint_state, self._joint_state_received = msg, received
        return received

    def snapshot(self) -> Snapshot:
        """Return the latest messages, read together, and the joint state's age now."""
        now = self._clock()
        with self._lock:
            age = None if self._joint_state is None else now - self._joint_state_received
            return Snapshot(self._start_pose, self._start_pose_fresh, self._target_pose,
                            self._obstacles, self._joint_state, age)

    def start_pose_used(self, msg: PoseStamped | None) -> None:
        """Note that a plan from ``msg`` succeeded: later plans start from the arm's state."""
        with self._lock:
            if msg is not None and self._start_pose is msg:
                self._start_pose_fresh = False
