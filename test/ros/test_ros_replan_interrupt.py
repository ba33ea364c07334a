"""
Cancel and preemption of a replanning goal while it is REPLANNING, in one process.

The planner and the fake arm run in-process, the fake arm in real time; an obstacle published
onto the rest of the path mid-motion makes the goal stop the arm and replan, and the client
then cancels the goal, or sends a newer one, while the arm brakes or while the replan is
searched (the arm at rest). The arm must end at rest where its stop ends with nothing more
sent, and the node must go on serving. Every bound on time is a liveness bound.
"""

from __future__ import annotations

import time

from action_msgs.msg import GoalStatus
import numpy as np
import pytest
from support.replanning import OBSTACLE, replanning_goal, start_goal, states_since, TARGET
from support.ros_checks import independent_violations
from support.ros_graph import RosGraph
from support.waiting import wait_for
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.ros.messages import conversions

pytestmark = pytest.mark.timeout(120)

ARM = TwoLinkArm()
CLEARANCE = 0.02                                           # config/planner.yaml
Q_TARGET = ARM.inverse(np.array(TARGET))
#: Gentle brakes (rad/s^2): the stop lasts about 1.5 s, the window of the cancel.
SLOW_BRAKES = {'seed': 1, 'max_planning_time': 10.0, 'max_acceleration': [0.4, 0.4]}
#: Every plan (the replan too) searches until its budget, with the paper's GA (no shortcut
#: such as the straight joint motion): the replan outlasts the stop.
LONG_SEARCH = {'seed': 1, 'generations': 10**8, 'stagnation_generations': 0,
               'max_planning_time': 4.0}


def block_the_rest(client: object, record: object) -> tuple[tuple[float, float], float]:
    """Publish an obstacle on the rest of the path once the arm has gone a quarter of it."""
    assert wait_for(lambda: client.trajectories), 'no trajectory was sent'
    plan = np.array([p.positions for p in client.trajectories[0].points])
    quarter = plan[0, 0] + 0.25 * (plan[-1, 0] - plan[0, 0])
    assert wait_for(lambda: client.latest_state().position[0] >= quarter, 30.0)
    new = tuple(ARM.forward(plan[int(0.65 * len(plan))]))
    published = time.monotonic()
    client.obstacles_publisher.publish(conversions.points_to_pose_array([OBSTACLE, new],
                                                                        'base_link'))
    record.wait_feedback(lambda f: f.state == 'REPLANNING')
    return new, published


def seen_at_rest(planner: object) -> bool:
    """Return True once the goal saw the arm at rest where its stop ends (its replan goes on)."""
    events = list(planner.replan_events)
    return bool(events) and events[-1].rest_at is not None


def at_rest_with_nothing_more_sent(planner: object, arm: object, client: object) -> None:
    """Check that the arm rests where its stop ends, only the plan and the stop sent."""
    assert wait_for(lambda: not arm.playing, 10.0)
    assert wait_for(lambda: not planner.planning, 10.0)  # the replan was canceled
    stop = client.trajectories[1]
    assert stop.header.stamp.sec > 0 and list(stop.points[-1].velocities) == [0.0, 0.0]
    assert np.max(np.abs(arm.state.q - stop.points[-1].positions)) <= 1e-9
    client.next_states(25)  # a trajectory sent before these states would have arrived
    assert len(client.trajectories) == 2 and arm.accepted_count == 2
    assert arm.rejected_count == 0 and not arm.playing


def test_a_cancel_while_the_arm_brakes_ends_canceled_at_rest_and_the_node_serves_on(
        ros_graph: RosGraph) -> None:
    planner, arm, client, record = start_goal(ros_graph, SLOW_BRAKES)
    new, published = block_the_rest(client, record)
    assert arm.playing  # the stop lasts about 1.5 s: the cancel comes while the arm brakes
    record.cancel()
    status, result = record.result(30.0)
    assert status == GoalStatus.STATUS_CANCELED, result.outcome
    assert result.outcome.name == 'CANCELED' and not result.executed
    reason = result.outcome.reason
    assert reason.startswith('canceled by the client while replanning'), reason
    assert 'the arm plays its stop to rest, the replan is dropped (no new trajectory was ' \
        'sent)' in reason
    assert result.replans == 1
    at_rest_with_nothing_more_sent(planner, arm, client)
    assert independent_violations(states_since(client, published), [OBSTACLE, new],
                                  CLEARANCE) == (0, 0)
    # The node serves on: a next goal from where the arm stopped arrives.
    status, result = client.send_goal(replanning_goal()).result(60.0)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.outcome
    assert result.executed and result.replans == 0
    assert np.max(np.abs(arm.state.q - Q_TARGET)) <= planner.settings.goal_tolerance


def test_a_cancel_while_the_replan_is_searched_ends_canceled_at_rest(
        ros_graph: RosGraph) -> None:
    planner, arm, client, record = start_goal(ros_graph, LONG_SEARCH, preset='paper')
    block_the_rest(client, record)
    assert wait_for(lambda: seen_at_rest(planner), 10.0)
    assert planner.planning  # the replan searches for 4 s: the cancel comes meanwhile
    record.cancel()
    status, result = record.result(30.0)
    assert status == GoalStatus.STATUS_CANCELED, result.outcome
    reason = result.outcome.reason
    assert reason.startswith('canceled by the client while replanning'), reason
    assert 'the arm is at rest where it stopped, the replan is dropped' in reason
    assert result.replans == 1 and not result.executed
    at_rest_with_nothing_more_sent(planner, arm, client)
    status, result = client.send_goal(replanning_goal(max_planning_time=1.0)).result(60.0)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.outcome
    assert np.max(np.abs(arm.state.q - Q_TARGET)) <= planner.settings.goal_tolerance


def test_a_newer_goal_preempts_a_goal_whose_arm_brakes_and_starts_where_it_rests(
        ros_graph: RosGraph) -> None:
    planner, arm, client, first = start_goal(ros_graph, SLOW_BRAKES)
    new, published = block_the_rest(client, first)
    assert arm.playing  # the newer goal comes while the arm brakes
    second = client.send_goal(replanning_goal())
    status, result = first.result(30.0)
    assert status == GoalStatus.STATUS_ABORTED and result.outcome.name == 'PREEMPTED'
    assert result.outcome.reason.startswith('preempted by a newer goal (request '), result.outcome
    assert 'while replanning' in result.outcome.reason and not result.executed
    status, newer = second.result(60.0)
    assert status == GoalStatus.STATUS_SUCCEEDED, newer.outcome
    assert newer.executed and newer.replans == 0
    assert np.max(np.abs(arm.state.q - Q_TARGET)) <= planner.settings.goal_tolerance
    # The newer plan starts where the stop ends, sent once the arm rested there.
    assert len(client.trajectories) == 3 and arm.rejected_count == 0
    stop, sent = client.trajectories[1], client.trajectories[2]
    assert np.max(np.abs(np.subtract(sent.points[0].positions,
                                     stop.points[-1].positions))) <= 1e-9
    assert independent_violations(states_since(client, published), [OBSTACLE, new],
                                  CLEARANCE) == (0, 0)


def test_a_newer_goal_preempts_a_goal_whose_replan_is_searched(ros_graph: RosGraph) -> None:
    planner, arm, client, first = start_goal(ros_graph, LONG_SEARCH, preset='paper')
    new, published = block_the_rest(client, first)
    assert wait_for(lambda: seen_at_rest(planner), 10.0)
    assert planner.planning
    second = client.send_goal(replanning_goal(max_planning_time=1.0))
    status, result = first.result(30.0)
    assert status == GoalStatus.STATUS_ABORTED and result.outcome.name == 'PREEMPTED'
    assert 'while replanning' in result.outcome.reason, result.outcome
    assert 'the arm is at rest where it stopped' in result.outcome.reason
    status, newer = second.result(60.0)
    assert status == GoalStatus.STATUS_SUCCEEDED, newer.outcome
    assert newer.executed and len(client.trajectories) == 3 and arm.rejected_count == 0
    assert np.max(np.abs(arm.state.q - Q_TARGET)) <= planner.settings.goal_tolerance
    assert independent_violations(states_since(client, published), [OBSTACLE, new],
                                  CLEARANCE) == (0, 0)
