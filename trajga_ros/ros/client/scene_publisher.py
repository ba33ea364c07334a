"""
What ``trajga request`` publishes before a chain goal, and the joint names it reads.

:class:`ScenePublisher` works on the client's node, spun from the calling thread:

- :meth:`~ScenePublisher.publish_objects`: the scene's collision objects on
  ``collision_objects``, reliable and transient_local with a depth of the number of objects (a
  planner that subscribes later still gets all of them), once the planner subscribes, and
  acknowledged before the goal is sent;
- :meth:`~ScenePublisher.start_cloud`: the point cloud on ``obstacle_cloud`` with the
  sensor-data profile the planner subscribes with (best effort, volatile), once the planner
  subscribes, then again at :data:`CLOUD_RATE` Hz while the client waits, as a depth camera
  would: a best-effort message may be lost, and the planner keeps the latest;
- :meth:`~ScenePublisher.joint_names`: the names of the arm's ``joint_states``, for a
  ``--joints`` goal given without ``--joint-names``.

Every wait is bounded by ``wait`` seconds and ends with :class:`SceneUnavailable` and the reason.
"""

from __future__ import annotations

from collections.abc import Callable
import time

from rclpy.duration import Duration
from rclpy.node import Node
import rclpy.qos
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState, PointCloud2
from trajga_interfaces.msg import CollisionObject

#: Hz at which the cloud is published again while the client waits.
CLOUD_RATE = 5.0
#: Cloud messages sent (one period apart) before the goal, so that one has arrived.
CLOUD_LEAD = 3


class SceneUnavailable(RuntimeError):
    """Nobody subscribed the scene's topics, or no joint_states came, in time."""


class ScenePublisher:
    """
    Publish a scene's objects and a cloud on ``node``; read the arm's joint names.

    :param node: the client's node (its namespace is the planner's).
    :param spin_once: processes the node's callbacks for at most the given seconds.
    :param wait: seconds to wait for a subscriber or a message.
    """

    def __init__(self, node: Node, spin_once: Callable[[float], None], wait: float) -> None:
        self.node = node
        self.spin_once = spin_once
        self.wait = wait
        self.cloud_count = 0
        self._objects = None
        self._cloud = None
        self._cloud_msg: PointCloud2 | None = None
        self._timer = None

    def _await_subscriber(self, publisher, what: str) -> None:
        deadline = time.monotonic() + self.wait
        while publisher.get_subscription_count() == 0:
            if time.monotonic() > deadline:
                raise SceneUnavailable(
                    f'nobody subscribes {publisher.topic_name} after {self.wait:g} s: is the '
                    f'planner running and does it take {what} (same ROS_DOMAIN_ID, namespace)?')
            self.spin_once(0.02)

    def publish_objects(self, objects: list[CollisionObject]) -> None:
        """
        Publish collision objects, latched, and wait until the planner acknowledged them.

        :raises SceneUnavailable: when nobody subscribes ``collision_objects`` in time.
        """
        if not objects:
            return
        qos = QoSProfile(depth=len(objects), history=HistoryPolicy.KEEP_LAST,
                         reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._objects = self.node.create_publisher(CollisionObject, 'collision_objects', qos)
        self._await_subscriber(self._objects, 'collision objects')
        stamp = self.node.get_clock().now().to_msg()
        for msg in objects:
            msg.header.stamp = stamp
            self._objects.publish(msg)
        if not self._objects.wait_for_all_acked(Duration(seconds=self.wait)):
            raise SceneUnavailable(f'the planner did not acknowledge the collision objects on '
                                   f'{self._objects.topic_name} within {self.wait:g} s')

    def start_cloud(self, msg: PointCloud2) -> None:
        """
        Publish a cloud once the planner subscribes, then at :data:`CLOUD_RATE` Hz.

        Returns after :data:`CLOUD_LEAD` messages, so that one of them has most likely arrived
        before the goal (best effort gives no acknowledgement to wait for).

        :raises SceneUnavailable: when nobody subscribes ``obstacle_cloud`` in time.
        """
        self._cloud = self.node.create_publisher(PointCloud2, 'obstacle_cloud',
                                                 rclpy.qos.qos_profile_sensor_data)
        self._cloud_msg = msg
        self._await_subscriber(self._cloud, 'point clouds')
        self._publish_cloud()
        self._timer = self.node.create_timer(1.0 / CLOUD_RATE, self._publish_cloud)
        deadline = time.monotonic() + max(self.wait, CLOUD_LEAD / CLOUD_RATE * 2)
        while self.cloud_count < CLOUD_LEAD and time.monotonic() < deadline:
            self.spin_once(0.05)

    def _publish_cloud(self) -> None:
        self._cloud_msg.header.stamp = self.node.get_clock().now().to_msg()
        self._cloud.publish(self._cloud_msg)
        self.cloud_count += 1

    def joint_names(self, count: int) -> tuple[str, ...]:
        """
        Return the names of the arm's ``joint_states`` when they are ``count``.

        :raises SceneUnavailable: when no joint_states arrive in time, or they name another
            number of joints (then ``--joint-names`` must say which).
        """
        received: list[JointState] = []
        subscription = self.node.create_subscription(JointState, 'joint_states',
                                                     received.append, 10)
        try:
            deadline = time.monotonic() + self.wait
            while not received and time.monotonic() < deadline:
                self.spin_once(0.05)
        finally:
            self.node.destroy_subscription(subscription)
        topic = self.node.resolve_topic_name('joint_states')
        if not received:
            raise SceneUnavailable(f'no joint_states on {topic} within {self.wait:g} s to name '
                                   f'the {count} values of --joints: give --joint-names')
        names = tuple(received[-1].name)
        if len(names) != count:
            raise SceneUnavailable(f'{topic} names {len(names)} joints {list(names)}, --joints '
                                   f'gave {count} values: give --joint-names')
        return names

    def close(self) -> None:
        """Stop republishing the cloud."""
        if self._timer is not None:
            self.node.destroy_timer(self._timer)
            self._timer = None
