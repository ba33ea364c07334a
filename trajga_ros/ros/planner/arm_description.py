"""
The arm's geometry from ``robot_description``: a subscription that parses every URDF it gets.

robot_state_publisher publishes the URDF once, latched (std_msgs/String, reliable,
transient_local, depth 1), so a node that starts later still receives it; a new one replaces it
when its parameter changes. :class:`RobotDescriptionSubscriber` subscribes with that QoS (which
also matches a volatile publisher), reads each URDF with :func:`trajga_ros.io.urdf.parse_arm`
from the node's planning frame down to its tip link (asked at every message, so a parameter
change is seen by the next URDF), and hands the :class:`~trajga_ros.io.urdf.ArmDescription` to
``on_arm``, or the reason of the refusal to ``on_refused``, logging either way; a URDF that is
not the two-link form goes to ``on_chain`` when given (the node reads it as a serial chain).
What to do with it (keep it, apply it on top of the parameters) is the node's.
"""

from __future__ import annotations

from collections.abc import Callable

from rclpy.callback_groups import CallbackGroup
from rclpy.node import Node
from std_msgs.msg import String
from trajga_ros.io.urdf import ArmDescription, parse_arm, UrdfError
from trajga_ros.ros.support.node_support import LATCHED_QOS

#: The topic, relative: a namespace moves it with the node (``/arm1/robot_description``).
ROBOT_DESCRIPTION_TOPIC = 'robot_description'
#: robot_state_publisher's QoS: reliable, transient_local, depth 1.
ROBOT_DESCRIPTION_QOS = LATCHED_QOS


class RobotDescriptionSubscriber:
    """
    Subscribe ``robot_description`` and turn every URDF into an arm description or a refusal.

    :param node: the node that owns the subscription (and whose logger is used).
    :param base_frame: returns the frame joint 1 must hang from (the planner's ``frame_id``).
    :param tip_link: returns the end-effector link (the planner's ``tip_link``).
    :param on_arm: receives the description of an accepted URDF.
    :param on_refused: receives the reason a URDF is refused (one line); None: only logged.
    :param callback_group: the subscription's callback group (default: the node's).
    :param on_chain: receives a URDF that is not the planar two-link form, and why it is not
        (the node then reads it as a serial chain and logs what it does with it); None: such a
        URDF is refused here.
    """

    def __init__(self, node: Node, *, base_frame: Callable[[], str],
                 tip_link: Callable[[], str], on_arm: Callable[[ArmDescription], None],
                 on_refused: Callable[[str], None] | None = None,
                 callback_group: CallbackGroup | None = None,
                 on_chain: Callable[[str, str], None] | None = None) -> None:
        self._node = node
        self._base_frame = base_frame
        self._tip_link = tip_link
        self._on_arm = on_arm
        self._on_refused = on_refused
        self._on_chain = on_chain
        self.received = 0
        self.subscription = node.create_subscription(
            String, ROBOT_DESCRIPTION_TOPIC, self._on_message, ROBOT_DESCRIPTION_QOS,
            callback_group=callback_group)

    def _on_message(self, msg: String) -> None:
        self.received += 1
        topic = self.subscription.topic_name
        try:
            description = parse_arm(msg.data, self._base_frame(), self._tip_link())
        except UrdfError as exc:
            reason = str(exc)
            if self._on_chain is not None:
                self._on_chain(msg.data, reason)
                return
            self._node.get_logger().error(
                f'{topic}: URDF refused, keeping the geometry in use: {reason}')
            if self._on_refused is not None:
                self._on_refused(reason)
            return
        self._node.get_logger().info(f'{topic}: arm read from the URDF: {description.summary()}')
        self._on_arm(description)
