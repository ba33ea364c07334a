"""
Tests of a plan that starts from the arm's joint state, through the ROS interface.

The arm's state is the start configuration itself, not only its end-effector position: with a
joint 1 whose range spans more than a turn, the same position is reached on two turns, and the
plan must start on the one the arm is in (a state on the other turn was once refused as "not on
the elbow branch", a false refusal). Only joint 2 decides the elbow branch.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.testing import assert_allclose
import pytest
from sensor_msgs.msg import JointState
from support.ros_graph import RosGraph
from support.typed_goals import typed_request
from trajga_interfaces.srv import ComputeTrajectory
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.ros.messages import conversions

pytestmark = pytest.mark.timeout(90)

NAMES = ['joint1', 'joint2']
TARGET = (-1.2, 0.9)
#: Joint 1 over more than a turn: -4..4 rad.
WIDE = {'joint_limits_lower': [-4.0, 0.0], 'joint_limits_upper': [4.0, math.pi],
        'seed': 3, 'generations': 40}


def compute_from_state(ros_graph: RosGraph, q: Any) -> Any:
    """Publish the joint state ``q`` (rad) and ask compute_trajectory to plan from it."""
    client = ros_graph.client()
    publisher = client.create_publisher(JointState, 'joint_states', 10)
    client.publish(publisher, conversions.joint_state(NAMES, q))  # stored when it returns
    return client.compute(typed_request(ComputeTrajectory.Request, TARGET))


@pytest.mark.parametrize('turn', [0.0, -2.0 * math.pi], ids=['turn_0', 'turn_minus_1'])
def test_the_plan_starts_on_the_turn_of_joint_1_the_arm_is_in(ros_graph: RosGraph,
                                                              turn: float) -> None:
    q = np.array([2.9 + turn, 0.8])
    assert TwoLinkArm(joint_limits=np.array([[-4.0, 4.0], [0.0, math.pi]])).within_limits(q)
    ros_graph.planner(**WIDE)
    response = compute_from_state(ros_graph, q)
    assert response.outcome.name == 'SUCCEEDED', response.outcome
    points = response.trajectory.points
    assert_allclose(points[0].positions, q, atol=1e-9)
    arm = TwoLinkArm(joint_limits=np.array([[-4.0, 4.0], [0.0, math.pi]]))
    assert_allclose(arm.forward(np.array(points[-1].positions)), TARGET, atol=1e-6)
    assert all(-4.0 - 1e-9 <= p.positions[0] <= 4.0 + 1e-9 for p in points)


def test_a_state_on_the_other_elbow_branch_is_still_refused(ros_graph: RosGraph) -> None:
    ros_graph.planner(**{**WIDE, 'joint_limits_lower': [-4.0, -math.pi]})
    response = compute_from_state(ros_graph, [1.0, -0.8])  # elbow up; the planner plans down
    assert response.outcome.name == 'START_UNREACHABLE', response.outcome
    assert 'elbow-down branch' in response.outcome.reason
    assert not response.trajectory.points
