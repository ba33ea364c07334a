"""
A serial arm's plans executed by a seven-joint fake arm (issue 19).

Arrival, a cancel and a newer goal while it moves (the stop along its path), replanning.
"""

from __future__ import annotations

from typing import Any

from geometry_msgs.msg import Point, Pose, PoseArray
import numpy as np
import pytest
from support.panda_node import (
    GOAL,
    joint_goal,
    JOINTS,
    panda_arm,
    pose_goal,
    READY,
    reference_robot,
    start_panda,
)
from support.ros_graph import RosGraph
from support.waiting import WAIT, wait_for
from trajga_interfaces.action import PlanTrajectory
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.ros.messages import conversions


@pytest.fixture
def panda(ros_graph: RosGraph) -> tuple[Any, Any, Any]:
    """Start a planner given the Panda (with its SRDF), a client, and its publishers."""
    return start_panda(ros_graph)


def test_an_executed_goal_moves_the_arm_to_the_goal(panda: Any, ros_graph: RosGraph) -> None:
    planner, client, _ = panda
    arm = panda_arm(ros_graph, 10.0)
    assert wait_for(lambda: client.latest_state() is not None)
    record = client.send_goal(joint_goal(PlanTrajectory.Goal, GOAL, execute=True, replan=True))
    status, result = record.result()
    assert result.outcome.name == 'SUCCEEDED', result.outcome
    assert result.executed and result.replans == 0  # replan: executed without (logged)
    assert np.max(np.abs(arm.state.q - np.array(GOAL))) <= planner.settings.goal_tolerance
    assert list(client.trajectories[-1].joint_names) == JOINTS
    # From where it stopped, a pose goal back to READY (orientation counted).
    status, result = client.send_goal(pose_goal(PlanTrajectory.Goal, READY,
                                                execute=True)).result()
    assert result.outcome.name == 'SUCCEEDED' and result.executed, result.outcome
    reached = reference_robot().tip_position(arm.state.q)
    assert np.linalg.norm(reached - reference_robot().tip_position(np.array(READY))) < 2e-3


def test_a_cancel_while_executing_stops_the_chain(panda: Any, ros_graph: RosGraph) -> None:
    planner, client, _ = panda
    arm = panda_arm(ros_graph, 1.0)
    assert wait_for(lambda: client.latest_state() is not None)
    far = [2.0] + GOAL[1:]  # joint 1 turns 2 rad: a motion of some seconds
    record = client.send_goal(joint_goal(PlanTrajectory.Goal, far, execute=True))
    record.wait_feedback(lambda f: f.state == 'EXECUTING' and f.progress >= 0.2)
    record.cancel()
    status, result = record.result(10.0)
    assert result.outcome.name == 'CANCELED' and not result.executed, result.outcome
    assert 'the arm was stopped along its path' in result.outcome.reason, result.outcome.reason
    assert wait_for(lambda: len(client.trajectories) == 2), 'no stop was sent'
    stop = client.trajectories[1]
    assert list(stop.joint_names) == JOINTS
    assert wait_for(lambda: not arm.playing, timeout=WAIT)
    assert np.max(np.abs(np.array(stop.points[-1].positions) - arm.state.q)) \
        <= planner.settings.goal_tolerance


def test_a_newer_goal_preempts_an_executing_chain_and_starts_where_its_stop_ends(
        panda: Any, ros_graph: RosGraph) -> None:
    planner, client, _ = panda
    arm = panda_arm(ros_graph, 1.0)
    assert wait_for(lambda: client.latest_state() is not None)
    far = [2.0] + GOAL[1:]
    first = client.send_goal(joint_goal(PlanTrajectory.Goal, far, execute=True))
    first.wait_feedback(lambda f: f.state == 'EXECUTING' and f.progress >= 0.2)
    second = client.send_goal(joint_goal(PlanTrajectory.Goal, READY, execute=True))
    _, result = first.result(30.0)
    assert result.outcome.name == 'PREEMPTED', result.outcome
    assert 'the arm was stopped along its path' in result.outcome.reason, result.outcome.reason
    _, result = second.result(60.0)
    assert result.outcome.name == 'SUCCEEDED' and result.executed, result.outcome
    stop = client.trajectories[1]
    start = conversions.trajectory_from_msg(result.trajectory, JOINTS).q[0]
    np.testing.assert_allclose(start, stop.points[-1].positions, atol=1e-9)
    assert np.max(np.abs(arm.state.q - np.array(READY))) <= planner.settings.goal_tolerance


def test_an_obstacle_on_the_rest_of_the_path_stops_the_chain_and_it_replans(
        panda: Any, ros_graph: RosGraph) -> None:
    planner, client, _ = panda
    arm = panda_arm(ros_graph, 0.5)
    assert wait_for(lambda: client.latest_state() is not None)
    far = np.array([2.0] + GOAL[1:])
    robot = reference_robot()
    # Where the straight joint motion (the least T) has the hand at 70 % of the way.
    point = robot.tip_position(np.array(READY) + 0.7 * (far - np.array(READY)))
    record = client.send_goal(joint_goal(PlanTrajectory.Goal, far.tolist(), execute=True,
                                         replan=True))
    record.wait_feedback(lambda f: f.state == 'EXECUTING' and f.progress >= 0.1)
    obstacles = PoseArray()
    obstacles.header.frame_id = 'panda_link0'
    obstacles.poses = [Pose(position=Point(x=float(point[0]), y=float(point[1]),
                                           z=float(point[2])))]
    client.publish(client.obstacles_publisher, obstacles)
    status, result = record.result(120.0)
    assert result.outcome.name == 'SUCCEEDED', result.outcome
    assert result.executed and result.replans >= 1
    assert record.feedbacks('REPLANNING')
    events = planner.replan_events
    assert events and events[0].kind == 'obstacles' and events[0].safe
    assert np.max(np.abs(arm.state.q - far)) <= planner.settings.goal_tolerance
    with client.lock:
        executed = [conversions.joint_state_positions(msg, JOINTS)[0]
                    for _, msg in client.joint_states]
    obstacles = Obstacles(points=np.array([point]))
    assert np.min(robot.clearance(np.array(executed), obstacles)) > 0.0
