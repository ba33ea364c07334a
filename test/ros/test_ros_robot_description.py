"""Tests of ros.planner.arm_description: the arm read from a latched robot_description."""

from __future__ import annotations

import threading

import pytest
from rclpy.node import Node
from std_msgs.msg import String
from support.ros_graph import LATCHED, RosGraph
from support.urdfs import other_arm_urdf, shipped_urdf
from support.waiting import wait_for
from trajga_ros.io.urdf import ArmDescription, parse_arm
from trajga_ros.ros.planner.arm_description import RobotDescriptionSubscriber


class Recorder:
    """What a RobotDescriptionSubscriber hands on, and the frames it is asked for."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.arms: list[ArmDescription] = []
        self.refusals: list[str] = []
        self.tip_link = 'tool0'

    def on_arm(self, description: ArmDescription) -> None:
        with self.lock:
            self.arms.append(description)

    def on_refused(self, reason: str) -> None:
        with self.lock:
            self.refusals.append(reason)

    def counts(self) -> tuple[int, int]:
        with self.lock:
            return len(self.arms), len(self.refusals)


def subscriber(ros_graph: RosGraph, recorder: Recorder,
               name: str = 'describer') -> RobotDescriptionSubscriber:
    node = ros_graph.add(Node(name, context=ros_graph.context))
    return RobotDescriptionSubscriber(node, base_frame=lambda: 'base_link',
                                      tip_link=lambda: recorder.tip_link,
                                      on_arm=recorder.on_arm, on_refused=recorder.on_refused)


def latched_publisher(ros_graph: RosGraph) -> object:
    """Create a publisher like robot_state_publisher's: reliable, transient_local, depth 1."""
    node = ros_graph.add(Node('state_publisher', context=ros_graph.context))
    return node.create_publisher(String, 'robot_description', LATCHED)


def test_a_latched_urdf_reaches_a_late_subscriber_and_a_new_one_replaces_it(
        ros_graph: RosGraph) -> None:
    publisher = latched_publisher(ros_graph)
    publisher.publish(String(data=shipped_urdf()))
    # Published before the subscriber exists: transient_local delivers it all the same.
    recorder = Recorder()
    reader = subscriber(ros_graph, recorder)
    assert wait_for(lambda: recorder.counts() == (1, 0)), recorder.counts()
    assert recorder.arms[0] == parse_arm(shipped_urdf(), 'base_link', 'tool0')
    assert recorder.arms[0].link_lengths == (1.0, 1.0)

    publisher.publish(String(data=other_arm_urdf(1.3, 0.6, ('shoulder', 'elbow'))))
    assert wait_for(lambda: recorder.counts() == (2, 0)), recorder.counts()
    other = recorder.arms[1]
    assert other.joint_names == ('shoulder', 'elbow')
    assert other.link_lengths == pytest.approx((1.3, 0.6))
    assert reader.received == 2


@pytest.mark.parametrize('urdf, reason', [
    ('not xml at all', 'robot_description is not valid XML'),
    ('<urdf/>', 'robot_description has <urdf> at the top, not <robot>'),
    (other_arm_urdf(1.0, 1.0).replace('<axis xyz="0 0 1"/>', '<axis xyz="0 1 0"/>', 1),
     "joint 'joint1': axis (0.0, 1.0, 0.0) is tilted"),
])
def test_a_bad_urdf_is_refused_with_the_reason_and_nothing_is_applied(
        ros_graph: RosGraph, urdf: str, reason: str) -> None:
    recorder = Recorder()
    subscriber(ros_graph, recorder)
    publisher = latched_publisher(ros_graph)
    assert wait_for(lambda: publisher.get_subscription_count() == 1)
    publisher.publish(String(data=urdf))
    assert wait_for(lambda: recorder.counts() == (0, 1)), recorder.counts()
    assert recorder.refusals[0].startswith(reason), recorder.refusals
    # A good one after the refusal is still read.
    publisher.publish(String(data=shipped_urdf()))
    assert wait_for(lambda: recorder.counts() == (1, 1)), recorder.counts()


def test_the_tip_link_is_asked_for_at_every_urdf(ros_graph: RosGraph) -> None:
    """A parameter change (here the tip link) applies to the next URDF received."""
    recorder = Recorder()
    recorder.tip_link = 'flange'
    subscriber(ros_graph, recorder)
    publisher = latched_publisher(ros_graph)
    assert wait_for(lambda: publisher.get_subscription_count() == 1)
    publisher.publish(String(data=shipped_urdf()))
    assert wait_for(lambda: recorder.counts() == (0, 1)), recorder.counts()
    assert "tip link 'flange'" in recorder.refusals[0]
    recorder.tip_link = 'tool0'
    publisher.publish(String(data=shipped_urdf()))
    assert wait_for(lambda: recorder.counts() == (1, 1)), recorder.counts()


def test_without_on_refused_a_refusal_is_only_logged(ros_graph: RosGraph) -> None:
    node = ros_graph.add(Node('describer', context=ros_graph.context))
    arms: list[ArmDescription] = []
    reader = RobotDescriptionSubscriber(node, base_frame=lambda: 'base_link',
                                        tip_link=lambda: 'tool0', on_arm=arms.append)
    publisher = latched_publisher(ros_graph)
    assert wait_for(lambda: publisher.get_subscription_count() == 1)
    publisher.publish(String(data='<robot/>'))
    assert wait_for(lambda: reader.received == 1)
    assert not arms
    publisher.publish(String(data=shipped_urdf()))
    assert wait_for(lambda: len(arms) == 1)
    assert reader.received == 2
    assert reader.subscription.topic_name == '/robot_description'
