"""
Tests of the plan_trajectory action in one process: plan only, execute, cancel, preemption.

The planner and the fake arm run in-process (the fake arm plays faster than real time where
the test only needs the end); the client is a plain rclpy ActionClient written against
docs/ros.md. Every bound on time is a liveness bound.
"""

from __future__ import annotations

import math
import time

from action_msgs.msg import GoalStatus
import numpy as np
from numpy.testing import assert_allclose
import pytest
from rclpy.action import ActionClient
from rclpy.node import Node
from support.ros_checks import independent_violations
from support.ros_graph import check_trajectory_is_acceptable, RosGraph
from support.typed_goals import ready_client, typed_request
from support.urdfs import shipped_urdf
from support.waiting import quiet, wait_for
from trajga_interfaces.action import PlanTrajectory
from trajga_interfaces.msg import PlanOutcome
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.planner.typed_interface import FEEDBACK_PERIOD

pytestmark = pytest.mark.timeout(90)

START, TARGET, OBSTACLE = (1.7, 0.8), (-1.8, 0.2), (-0.2, 1.5)
ARM = TwoLinkArm()
CLEARANCE = 0.02                                           # config/planner.yaml
Q0 = np.array([0.08996508463129005, 0.6997549963688924])   # config/fake_arm.yaml: START
Q_TARGET = ARM.inverse(np.array(TARGET))
#: Small GA settings: these tests are about the interface, not the quality of the plan.
QUICK = {'seed': 1, 'generations': 30}
#: The paper's GA goes on until its budget, preempted or canceled (no stagnation stop).
ENDLESS = {'seed': 1, 'generations': 10**8, 'stagnation_generations': 0,
           'max_planning_time': 30.0}


def goal(target: tuple[float, float] = TARGET, **fields: object) -> PlanTrajectory.Goal:
    return typed_request(PlanTrajectory.Goal, target, **fields)


def test_a_plan_only_goal_returns_the_plan_and_leaves_the_arm_still(ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    arm = ros_graph.fake_arm(time_scale=10.0, publish_rate=100.0)
    client = ready_client(ros_graph, [OBSTACLE])
    with client.lock:
        since = len(client.joint_states)
    status, result = client.send_goal(goal()).result()
    assert status == GoalStatus.STATUS_SUCCEEDED
    outcome = result.outcome
    assert (outcome.code, outcome.name, outcome.reason) == (PlanOutcome.SUCCEEDED, 'SUCCEEDED', '')
    assert not result.executed and result.replans == 0 and result.request_id >= 1
    check_trajectory_is_acceptable(result.trajectory, Q0)
    q = np.array([p.positions for p in result.trajectory.points])
    assert_allclose(q[-1], Q_TARGET, atol=1e-9)
    assert independent_violations(q, [OBSTACLE], CLEARANCE) == (0, 0)
    points = conversions.path_to_points(result.path)
    assert result.path.header.frame_id == 'base_link'
    assert_allclose(points[[0, -1]], [START, TARGET], atol=1e-6)
    assert math.isfinite(result.cost) and result.cost > 1.5  # the paper's optimum: 1.89 rad
    assert result.generations >= 1 and result.planning_time > 0.0
    # Nothing was sent: the arm holds its state, and keeps publishing it.
    client.next_states(25)
    assert not client.trajectories
    assert (arm.accepted_count, arm.rejected_count) == (0, 0) and not arm.playing
    with client.lock:
        states = np.array([msg.position for _, msg in client.joint_states[since:]])
    assert len(states) > 10
    assert_allclose(states, np.broadcast_to(Q0, states.shape), atol=0.0)


def test_an_executed_goal_reaches_the_target_and_reports_its_feedback(
        ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(seed=1, max_planning_time=30.0)
    # Three times real time: about a second of execution, five feedbacks a second.
    arm = ros_graph.fake_arm(time_scale=3.0, publish_rate=100.0)
    client = ready_client(ros_graph, [OBSTACLE])
    record = client.send_goal(goal(execute=True, preset='paper'))
    status, result = record.result()
    assert status == GoalStatus.STATUS_SUCCEEDED, result.outcome
    assert result.outcome.name == 'SUCCEEDED' and result.executed
    assert np.max(np.abs(arm.state.q - Q_TARGET)) <= planner.settings.goal_tolerance
    assert arm.accepted_count == 1 and arm.rejected_count == 0
    # The trajectory returned is the one the arm was sent.
    assert wait_for(lambda: client.trajectories)
    [sent] = client.trajectories
    assert [p.positions for p in sent.points] == [p.positions for p in result.trajectory.points]

    feedback = record.feedbacks()
    states = [f.state for f in feedback]
    planning, executing = record.feedbacks('PLANNING'), record.feedbacks('EXECUTING')
    assert states == ['PLANNING'] * len(planning) + ['EXECUTING'] * len(executing), states
    first = planning[0]
    assert (first.generation, first.feasible, first.best_cost) == (0, False, math.inf)
    assert len(planning) >= 2 and all(f.max_generations == 500 for f in planning)  # paper's
    generations = [f.generation for f in planning]
    assert generations == sorted(set(generations)) and generations[-1] <= result.generations
    for f in planning:
        assert math.isfinite(f.best_cost) == f.feasible
    feasible = [f.best_cost for f in planning if f.feasible]
    assert feasible == sorted(feasible, reverse=True)  # a feasible best never gets worse
    assert len(executing) >= 2
    progress = [f.progress for f in executing]
    assert progress == sorted(progress) and 0.0 <= progress[0] < progress[-1] <= 1.0
    assert all(f.best_cost == result.cost and f.feasible for f in executing)
    elapsed = [f.elapsed for f in feedback]
    assert elapsed == sorted(elapsed)
    # A bounded rate: about one feedback per period, not one per generation or joint state.
    assert len(feedback) <= elapsed[-1] / FEEDBACK_PERIOD + 4


def test_a_trajectory_the_arm_refuses_is_control_failed(ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK, execution_start_timeout=0.5)
    arm = ros_graph.fake_arm(time_scale=10.0, publish_rate=100.0)
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    elsewhere = ARM.forward(np.array([1.0, 1.0]))  # far from the arm's state (Q0)
    started = time.monotonic()
    status, result = client.send_goal(goal(start=elsewhere, execute=True)).result()
    assert status == GoalStatus.STATUS_ABORTED
    outcome = result.outcome
    assert (outcome.code, outcome.name) == (PlanOutcome.CONTROL_FAILED, 'CONTROL_FAILED')
    assert 'the arm did not start moving within 0.5 s' in outcome.reason, outcome.reason
    assert "rad from the arm's state" in outcome.reason
    assert not result.executed and not result.trajectory.points and not result.path.poses
    assert math.isfinite(result.cost) and result.planning_time > 0.0  # the plan's figures
    assert time.monotonic() - started < 20.0
    assert arm.rejected_count == 1 and 'start_tolerance' in arm.last_rejection
    assert arm.accepted_count == 0
    assert_allclose(arm.state.q, Q0, atol=0.0)


def test_a_goal_canceled_while_planning_ends_canceled(ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(**ENDLESS)
    client = ros_graph.client()
    record = client.send_goal(goal(start=START, preset='paper', execute=True))
    record.wait_feedback(lambda f: f.generation >= 1)
    assert planner.planning
    response = record.cancel()
    assert len(response.goals_canceling) == 1
    status, result = record.result(20.0)  # a liveness bound: within a generation
    assert status == GoalStatus.STATUS_CANCELED
    assert (result.outcome.code, result.outcome.name) == (PlanOutcome.CANCELED, 'CANCELED')
    assert result.outcome.reason.startswith('canceled by the client after '), result.outcome
    assert not result.trajectory.points and not result.executed
    assert wait_for(lambda: not planner.planning)
    quiet()
    assert not client.trajectories  # nothing was sent


def test_a_goal_canceled_while_executing_stops_the_arm_short_of_the_target(
        ros_graph: RosGraph) -> None:
    """The cancel sends a stop (test_ros_cancel.py checks it along the path, in detail)."""
    ros_graph.planner(**QUICK)
    arm = ros_graph.fake_arm(time_scale=1.0, publish_rate=50.0)  # about 3 s of motion
    client = ready_client(ros_graph, [OBSTACLE])
    record = client.send_goal(goal(execute=True))
    record.wait_feedback(lambda f: f.state == 'EXECUTING' and f.progress > 0.0)
    record.cancel()
    status, result = record.result(10.0)
    assert status == GoalStatus.STATUS_CANCELED
    reason = result.outcome.reason
    assert result.outcome.name == 'CANCELED' and not result.executed
    assert reason.startswith('canceled by the client at ') and '% of the execution: ' in reason
    assert 'the arm was stopped along its path within the acceleration limits' in reason
    assert wait_for(lambda: len(client.trajectories) == 2)  # the plan, then the stop
    stop = client.trajectories[1]
    assert list(stop.points[-1].velocities) == [0.0, 0.0]
    assert wait_for(lambda: not arm.playing, 10.0)
    assert_allclose(arm.state.q, stop.points[-1].positions, atol=1e-9)
    assert np.max(np.abs(arm.state.q - Q_TARGET)) > 0.1  # stopped well short of the target
    assert (arm.accepted_count, arm.rejected_count) == (2, 0)


def test_a_newer_goal_preempts_a_goal_that_is_planning(ros_graph: RosGraph) -> None:
    ros_graph.planner(**ENDLESS)
    client = ros_graph.client()
    first = client.send_goal(goal(start=START, preset='paper'))
    first.wait_feedback(lambda f: f.generation >= 1)
    second = client.send_goal(goal(start=START, max_planning_time=0.5))
    status, result = first.result(10.0)
    assert status == GoalStatus.STATUS_ABORTED
    assert (result.outcome.code, result.outcome.name) == (PlanOutcome.PREEMPTED, 'PREEMPTED')
    assert 'preempted by a newer request' in result.outcome.reason
    status, newer = second.result(20.0)
    assert status == GoalStatus.STATUS_SUCCEEDED, newer.outcome
    assert newer.planning_time < 5.0  # its own budget of 0.5 s, not the node's 30 s
    assert newer.request_id > result.request_id


def test_a_newer_goal_preempts_a_goal_that_is_executing(ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    arm = ros_graph.fake_arm(time_scale=1.0, publish_rate=50.0)
    client = ready_client(ros_graph, [OBSTACLE])
    first = client.send_goal(goal(execute=True))
    first.wait_feedback(lambda f: f.state == 'EXECUTING')
    second = client.send_goal(goal(start=START))  # plan only
    status, result = first.result(10.0)
    assert status == GoalStatus.STATUS_ABORTED and result.outcome.name == 'PREEMPTED'
    assert result.outcome.reason.startswith(f'preempted by a newer goal (request '
                                            f'{result.request_id + 1}) at ')
    assert 'the arm was stopped along its path' in result.outcome.reason
    assert not result.executed
    status, newer = second.result(20.0)
    assert status == GoalStatus.STATUS_SUCCEEDED and not newer.executed
    client.next_states(25)  # a trajectory sent before these states would have arrived
    # The preempted goal stopped its arm; the plan-only goal sent nothing.
    assert len(client.trajectories) == 2 and (arm.accepted_count, arm.rejected_count) == (2, 0)
    assert wait_for(lambda: not arm.playing, 10.0)
    assert_allclose(arm.state.q, client.trajectories[1].points[-1].positions, atol=1e-9)


def test_a_bad_goal_is_aborted_with_its_outcome_and_leaves_the_running_goal_alone(
        ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(**ENDLESS)
    client = ros_graph.client()
    running = client.send_goal(goal(start=START, preset='paper'))
    running.wait_feedback(lambda f: f.generation >= 1)
    status, result = client.send_goal(goal((3.0, 0.0), start=START)).result(10.0)
    assert status == GoalStatus.STATUS_ABORTED
    assert (result.outcome.code, result.outcome.name) == (PlanOutcome.GOAL_UNREACHABLE,
                                                          'GOAL_UNREACHABLE')
    assert 'outside the reachable annulus' in result.outcome.reason
    assert planner.planning and not running.done
    running.cancel()
    assert running.result(10.0)[0] == GoalStatus.STATUS_CANCELED


def test_an_arm_whose_urdf_turns_joint_1_about_minus_z_is_planned_and_executed(
        ros_graph: RosGraph) -> None:
    """The URDF on robot_description gives the joint signs; the arm's own angles go out."""
    joint1 = '<axis xyz="0 0 1"/>\n    <limit lower="0.0" upper="3.141592653589793"'
    urdf = shipped_urdf().replace(
        joint1, '<axis xyz="0 0 -1"/>\n    <limit lower="-3.141592653589793" upper="0.0"', 1)
    assert '<axis xyz="0 0 -1"/>' in urdf
    q0_arm = Q0 * [-1, 1]  # the arm's own joint positions at START
    arm = ros_graph.fake_arm(time_scale=10.0, publish_rate=100.0, robot_description=urdf,
                             initial_positions=q0_arm.tolist())
    planner = ros_graph.planner(**QUICK)
    assert wait_for(lambda: planner.settings.joint_signs == (-1, 1)), planner.settings
    assert planner.settings.geometry_source.startswith('robot_description')
    client = ready_client(ros_graph, [OBSTACLE])
    status, result = client.send_goal(goal(execute=True)).result()
    assert status == GoalStatus.STATUS_SUCCEEDED, result.outcome
    assert result.executed
    # The planner started at START (from the arm's -q1) and the arm ends at its own -q1.
    assert_allclose(conversions.path_to_points(result.path)[0], START, atol=1e-6)
    q = np.array([p.positions for p in result.trajectory.points])
    assert_allclose(q[0], q0_arm, atol=1e-6)
    assert_allclose(q[-1], Q_TARGET * [-1, 1], atol=1e-9)
    assert np.all(q[:, 0] <= 1e-9)  # joint 1 turns the other way: its positions are <= 0
    assert_allclose(arm.state.q, Q_TARGET * [-1, 1], atol=planner.settings.goal_tolerance)
    assert arm.rejected_count == 0


def test_a_trajectory_another_request_sends_ends_the_goals_execution(ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    arm = ros_graph.fake_arm(time_scale=1.0, publish_rate=50.0)
    client = ready_client(ros_graph, [OBSTACLE])
    record = client.send_goal(goal(execute=True))
    record.wait_feedback(lambda f: f.state == 'EXECUTING')
    _, plan_status = client.plan(TARGET, start=START)  # GetPlan sends its plan to the arm
    assert plan_status['outcome'] == 'SUCCEEDED', plan_status
    status, result = record.result(10.0)
    assert status == GoalStatus.STATUS_ABORTED and result.outcome.name == 'PREEMPTED'
    assert result.outcome.reason.startswith(
        f'request {plan_status["request"]} (plan) sent a new trajectory to the arm at ')
    assert 'stopped' not in result.outcome.reason and not result.executed
    # The new trajectory replaces the playing one (the arm takes it up, or refuses it if it
    # starts elsewhere, as a controller would): no stop is sent.
    assert wait_for(lambda: np.max(np.abs(arm.state.q - Q_TARGET)) < 1e-9, 20.0)
    assert len(client.trajectories) == 2 and arm.accepted_count + arm.rejected_count == 2


def test_a_plan_to_execute_without_a_controller_is_control_failed_and_says_so(
        ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK, execution_start_timeout=0.5)
    # A bare client: nobody subscribes joint_trajectory (the TestClient would).
    node = ros_graph.add(Node('bare_client', context=ros_graph.context))
    action = ActionClient(node, PlanTrajectory, 'plan_trajectory')
    assert action.wait_for_server(timeout_sec=10.0)
    sent = action.send_goal_async(goal(start=START, execute=True))
    assert wait_for(sent.done) and sent.result().accepted
    answer = sent.result().get_result_async()
    assert wait_for(answer.done, 30.0)
    status, result = answer.result().status, answer.result().result
    assert status == GoalStatus.STATUS_ABORTED and result.outcome.name == 'CONTROL_FAILED'
    assert 'nobody subscribed joint_trajectory when the plan was sent' in result.outcome.reason
    assert 'no joint_states received within 0.5 s' in result.outcome.reason
