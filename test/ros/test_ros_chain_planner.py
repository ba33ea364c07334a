"""
The planner node plans for a serial arm from robot_description: the shipped Panda (issue 19).

Joint goals and ``tip_link`` pose goals through ``compute_trajectory``, ``plan_trajectory``,
``plan`` and ``plan_latest``; bad goals and a missing joint in ``joint_states``; held joints;
the heartbeat; a two-link planner beside a Panda planner.
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import Point
from nav_msgs.srv import GetPlan
import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from support.panda_node import (
    check_plan,
    GOAL,
    joint_goal,
    joint_state,
    JOINTS,
    MODEL_WAIT,
    PANDA_PARAMETERS,
    panda_urdf,
    pose_goal,
    READY,
    reference_robot,
    start_panda,
)
from support.ros_graph import LATCHED, RosGraph
from support.waiting import WAIT, wait_for
from trajga_interfaces.action import PlanTrajectory
from trajga_interfaces.msg import CollisionObject
from trajga_interfaces.srv import ComputeTrajectory


@pytest.fixture
def panda(ros_graph: RosGraph) -> tuple[Any, Any, Any]:
    """Start a planner given the Panda (with its SRDF), a client, and its publishers."""
    return start_panda(ros_graph)


def test_a_joint_goal_is_planned_through_the_service(panda: Any) -> None:
    planner, client, _ = panda
    assert 'panda' in planner.arm_summary and 'panda_hand' in planner.arm_summary
    response = client.compute(joint_goal(ComputeTrajectory.Request, GOAL), timeout=60.0)
    end = check_plan(response, READY)
    np.testing.assert_allclose(end, GOAL, atol=1e-9)


def test_a_pose_goal_is_planned_with_and_without_orientation(panda: Any) -> None:
    planner, client, _ = panda
    robot = reference_robot()
    target, quaternion = robot.tip_pose(np.array(GOAL))
    response = client.compute(pose_goal(ComputeTrajectory.Request, GOAL, frame='panda_link0'),
                              timeout=60.0)
    end = check_plan(response, READY)
    reached, turned = robot.tip_pose(end)
    assert np.linalg.norm(reached - target) < 1e-3
    assert abs(abs(float(np.dot(turned, quaternion))) - 1.0) < 1e-3
    loose = client.compute(pose_goal(ComputeTrajectory.Request, GOAL, position_only=True),
                           timeout=60.0)
    assert np.linalg.norm(robot.tip_position(check_plan(loose, READY)) - target) < 1e-3


def test_a_goal_through_the_action_is_planned_and_its_feedback_comes(panda: Any) -> None:
    planner, client, _ = panda
    record = client.send_goal(joint_goal(PlanTrajectory.Goal, GOAL))
    status, result = record.result()
    assert result.outcome.name == 'SUCCEEDED', result.outcome
    check_plan(result, READY)
    assert record.feedbacks('PLANNING')
    pose = client.send_goal(pose_goal(PlanTrajectory.Goal, GOAL, position_only=True))
    _, result = pose.result()
    check_plan(result, READY)


def test_bad_goals_are_refused_with_the_reason(panda: Any) -> None:
    planner, client, _ = panda
    goal = joint_goal(ComputeTrajectory.Request, GOAL)
    goal.goal_joints.position[0] = float('nan')
    response = client.compute(goal)
    assert response.outcome.name == 'INVALID_INPUT' and 'non-finite' in response.outcome.reason
    far = pose_goal(ComputeTrajectory.Request, GOAL, position_only=True)
    far.goal.pose.position.x = 3.0  # beyond the Panda's reach
    response = client.compute(far, timeout=60.0)
    assert response.outcome.name == 'GOAL_UNREACHABLE', response.outcome
    assert 'mm of the position' in response.outcome.reason
    framed = pose_goal(ComputeTrajectory.Request, GOAL, frame='map')
    response = client.compute(framed)
    assert response.outcome.name == 'INVALID_INPUT'
    assert "frame 'map'" in response.outcome.reason
    boxed = joint_goal(ComputeTrajectory.Request, GOAL)
    boxed.collision_objects = [CollisionObject(id='box')]
    response = client.compute(boxed)
    assert response.outcome.name == 'INVALID_INPUT', response.outcome
    assert 'collision_objects' in response.outcome.reason
    partial = joint_goal(ComputeTrajectory.Request, GOAL)
    partial.goal_joints = joint_state(JOINTS[:6], GOAL[:6])
    response = client.compute(partial)
    assert response.outcome.name == 'INVALID_INPUT'
    assert 'panda_joint7' in response.outcome.reason
    # A start in collision names the pair: obstacle points at the hand.
    hand = reference_robot().tip_position(np.array(READY))
    blocked = joint_goal(ComputeTrajectory.Request, GOAL)
    blocked.obstacles = [Point(x=float(hand[0]), y=float(hand[1]), z=float(hand[2]))]
    response = client.compute(blocked, timeout=60.0)
    assert response.outcome.name == 'START_IN_COLLISION', response.outcome
    assert 'panda_hand - point 1' in response.outcome.reason, response.outcome.reason


def test_a_missing_joint_in_joint_states_is_start_state_stale(panda: Any) -> None:
    planner, client, (_, states) = panda
    client.publish(states, joint_state(JOINTS[:5] + ['panda_finger_joint1'],
                                       READY[:5] + [0.0]))
    response = client.compute(joint_goal(ComputeTrajectory.Request, GOAL))
    assert response.outcome.name == 'START_STATE_STALE', response.outcome
    assert "'panda_joint6', 'panda_joint7'" in response.outcome.reason
    # start_joints (with use_current_state false) needs no joint_states.
    given = joint_goal(ComputeTrajectory.Request, GOAL, use_current_state=False)
    given.start_joints = joint_state(JOINTS, READY)
    check_plan(client.compute(given, timeout=60.0), READY)


def test_the_heartbeat_says_which_arm_is_planned_for(panda: Any) -> None:
    planner, client, _ = panda

    def arm() -> str:
        with client.lock:
            beats = [s for s in client.diagnostics if s.name.endswith(': planning')]
        values = [{kv.key: kv.value for kv in s.values} for s in beats]
        return next((v['arm'] for v in reversed(values) if v.get('state') == 'idle'
                     and 'arm' in v), '')
    assert wait_for(lambda: arm().startswith('serial arm panda'), timeout=WAIT), arm()
    assert 'panda_joint7' in arm() and "'panda_hand'" in arm() and 'building' not in arm()


def test_planning_joints_plans_a_subset_and_holds_the_others_at_joint_states(
        ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(**PANDA_PARAMETERS, planning_joints=JOINTS[:6])
    client = ros_graph.client()
    description = client.create_publisher(String, 'robot_description', LATCHED)
    client.publish(description, String(data=panda_urdf()))
    assert wait_for(lambda: planner.chain_arm is not None, timeout=MODEL_WAIT)
    assert planner.chain_arm.joint_names == tuple(JOINTS[:6])
    held = 0.3  # panda_joint7, held where joint_states has it
    states = client.create_publisher(JointState, 'joint_states', 10)
    client.publish(states, joint_state(JOINTS, READY[:6] + [held]))
    request = ComputeTrajectory.Request(use_current_state=True)
    request.goal_joints = joint_state(JOINTS[:6], GOAL[:6])
    response = client.compute(request, timeout=60.0)
    assert response.outcome.name == 'SUCCEEDED', response.outcome
    assert list(response.trajectory.joint_names) == JOINTS[:6]
    last = response.path.poses[-1].pose.position
    expected = reference_robot().tip_position(np.array(GOAL[:6] + [held]))
    np.testing.assert_allclose([last.x, last.y, last.z], expected, atol=1e-6)


def test_plan_and_plan_latest_take_a_tip_pose_for_a_serial_arm(panda: Any) -> None:
    planner, client, _ = panda
    response = client.call(client.latest_client, Trigger.Request())
    assert not response.success and 'no target' in response.message
    target = pose_goal(ComputeTrajectory.Request, GOAL).goal
    client.publish(client.target_publisher, target)
    response = client.call(client.latest_client, Trigger.Request(), timeout=60.0)
    assert response.success, response.message
    plan = GetPlan.Request(goal=target)  # an empty start frame: the arm's joint_states
    path = client.call(client.plan_client, plan, timeout=60.0).plan
    end = path.poses[-1].pose
    expected, quaternion = reference_robot().tip_pose(np.array(GOAL))
    np.testing.assert_allclose([end.position.x, end.position.y, end.position.z], expected,
                               atol=1e-3)
    assert abs(abs(np.dot([end.orientation.x, end.orientation.y, end.orientation.z,
                           end.orientation.w], quaternion)) - 1.0) < 1e-3
    plan.start.header.frame_id = 'panda_link0'
    assert not client.call(client.plan_client, plan).plan.poses  # refused: no start pose
    assert wait_for(lambda: client.statuses
                    and "leave start's frame_id empty" in client.statuses[-1].message)


def test_a_two_link_arm_and_a_panda_are_planned_side_by_side_in_namespaces(
        ros_graph: RosGraph) -> None:
    """Two planners of different kinds at once: /arm1 the paper's arm, /arm2 a Panda by URDF."""
    from support.ros_graph import parameters
    from support.typed_goals import typed_request
    from trajga_ros.ros.planner.planner_node import PlannerNode

    two_link = ros_graph.add(PlannerNode(context=ros_graph.context, namespace='arm1',
                                         parameter_overrides=parameters(seed=3)))
    chain = ros_graph.add(PlannerNode(context=ros_graph.context, namespace='arm2',
                                      parameter_overrides=parameters(**PANDA_PARAMETERS)))
    client = ros_graph.client()
    client.publish(client.create_publisher(String, '/arm2/robot_description', LATCHED),
                   String(data=panda_urdf()))
    assert wait_for(lambda: chain.chain_arm is not None, timeout=MODEL_WAIT), chain.arm_summary
    assert chain.arm_summary.startswith('serial arm panda') and two_link.chain_arm is None
    assert two_link.arm_summary.startswith('two-link arm')
    client.publish(client.create_publisher(JointState, '/arm2/joint_states', 10),
                   joint_state(JOINTS, READY))
    first = client.create_client(ComputeTrajectory, '/arm1/compute_trajectory')
    second = client.create_client(ComputeTrajectory, '/arm2/compute_trajectory')
    assert first.wait_for_service(timeout_sec=WAIT) and second.wait_for_service(timeout_sec=WAIT)
    pending = [client.call_async(second, joint_goal(ComputeTrajectory.Request, GOAL)),
               client.call_async(first, typed_request(ComputeTrajectory.Request, (-1.8, 0.2),
                                                      start=(1.7, 0.8)))]
    chain_response, planar = (client.result(future, 60.0) for future in pending)
    assert planar.outcome.name == 'SUCCEEDED', planar.outcome
    assert list(planar.trajectory.joint_names) == ['joint1', 'joint2']
    np.testing.assert_allclose(check_plan(chain_response, READY), GOAL, atol=1e-9)
