"""
The shipped Panda for the planner node's tests (issue 19), as topics send it.

Its URDF and SRDF, a planner given them, goals, the checks of a plan, a fake arm with its joints.

The URDF goes out with its mesh names made absolute (a URDF on a topic has no directory). The
covering cache holds the shipped Panda's coverings (``make kernels``), so its model is built in
a fraction of a second; :data:`MODEL_WAIT` bounds a cold fit.
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import PoseStamped
import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajga_ros.io.paths import config_path
from trajga_ros.robot.chain.robot import ChainRobot
from trajga_ros.ros.client.demo_setup import urdf_text
from trajga_ros.ros.messages import conversions

from support.ros_graph import LATCHED, RosGraph
from support.waiting import wait_for

PANDA = config_path('robots', 'panda')
JOINTS = [f'panda_joint{i}' for i in range(1, 8)]
READY = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
GOAL = [0.5, -0.4, 0.2, -2.0, 0.1, 1.8, 0.6]
#: Seconds the Panda's model may take to be ready (from the covering cache: below 1 s; a cold
#: fit of its meshes ~100 s).
MODEL_WAIT = 300.0
PANDA_PARAMETERS = {'frame_id': 'panda_link0', 'tip_link': 'panda_hand', 'clearance': 0.005,
                    'max_joint_state_age': 0.0, 'max_planning_time': 5.0, 'seed': 3}


def panda_urdf() -> str:
    """Return the shipped Panda's URDF with every mesh name absolute (``file://``)."""
    return urdf_text(PANDA / 'panda.urdf')


def panda_srdf() -> str:
    return (PANDA / 'panda.srdf').read_text(encoding='utf-8')


def reference_robot() -> ChainRobot:
    """Read the same Panda from its file, for the checks."""
    return ChainRobot.from_urdf(str(PANDA / 'panda.urdf'), 'panda_link0', 'panda_hand',
                                srdf=str(PANDA / 'panda.srdf'))


def joint_state(names: list[str], values: list[float]) -> JointState:
    return JointState(name=list(names), position=[float(v) for v in values])


def arm_state(client: Any, q: list[float]) -> JointState:
    """Build the arm's state: joints shuffled, with joints that are not planned."""
    names = ['panda_finger_joint1', 'other_robot_joint'] + JOINTS[::-1]
    return joint_state(names, [0.0, 1.0] + list(q)[::-1])


def start_panda(ros_graph: RosGraph) -> tuple[Any, Any, Any]:
    """
    Start a planner given the Panda on robot_description (with its SRDF), and a client.

    :return: the planner, the client, and its (robot_description, joint_states) publishers.
    """
    planner = ros_graph.planner(**PANDA_PARAMETERS)
    client = ros_graph.client()
    semantic = client.create_publisher(String, 'robot_description_semantic', LATCHED)
    semantic.publish(String(data=panda_srdf()))
    description = client.create_publisher(String, 'robot_description', LATCHED)
    client.publish(description, String(data=panda_urdf()))
    assert wait_for(lambda: planner.chain_arm is not None and
                    planner.chain_arm.source.srdf_given, timeout=MODEL_WAIT), \
        planner.arm_summary
    states = client.create_publisher(JointState, 'joint_states', 10)
    client.publish(states, arm_state(client, READY))
    return planner, client, (description, states)


def joint_goal(cls: Any, q: list[float], **fields: Any) -> Any:
    msg = cls()
    msg.goal_joints = joint_state(JOINTS[::-1], list(q)[::-1])  # any order
    msg.use_current_state = True
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


def pose_goal(cls: Any, q: list[float], position_only: bool = False, frame: str = '',
              **fields: Any) -> Any:
    """Build a goal at the tip pose of ``q`` (the reference robot's forward kinematics)."""
    position, quaternion = reference_robot().tip_pose(np.array(q))
    msg = cls()
    msg.goal = PoseStamped()
    msg.goal.header.frame_id = frame
    p, o = msg.goal.pose.position, msg.goal.pose.orientation
    p.x, p.y, p.z = (float(v) for v in position)
    o.x, o.y, o.z, o.w = (float(v) for v in quaternion)
    msg.position_only = position_only
    msg.use_current_state = True
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


def check_plan(response: Any, q_start: list[float]) -> np.ndarray:
    """Check a chain plan's trajectory (the planned joints' names) and path; return its end."""
    assert response.outcome.name == 'SUCCEEDED', response.outcome
    trajectory = conversions.trajectory_from_msg(response.trajectory, JOINTS)
    assert list(response.trajectory.joint_names) == JOINTS
    np.testing.assert_allclose(trajectory.q[0], q_start, atol=1e-9)
    np.testing.assert_allclose(trajectory.qd[-1], 0.0, atol=1e-9)
    robot = reference_robot()
    path = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z]
                     for p in response.path.poses])
    assert response.path.header.frame_id == 'panda_link0'
    np.testing.assert_allclose(path[0], robot.tip_position(np.array(q_start)), atol=1e-6)
    np.testing.assert_allclose(path[-1], robot.tip_position(trajectory.q[-1]), atol=1e-6)
    assert response.cost > 0.0
    return trajectory.q[-1]


def panda_arm(ros_graph: RosGraph, time_scale: float) -> Any:
    """
    Start a fake arm with the Panda's seven joints at READY (no URDF: joint names given).

    Its start tolerance takes a stop that arrives late on a busy machine (as the two-link
    arm's replanning tests do).
    """
    return ros_graph.fake_arm(joint_names=JOINTS, initial_positions=READY,
                              time_scale=time_scale, publish_rate=100.0, start_tolerance=0.2)
