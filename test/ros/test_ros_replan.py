"""
Tests of replanning while the arm moves (plan_trajectory with execute and replan), in one process.

The planner and the fake arm run in-process, the fake arm in real time; obstacles are
published mid-motion by the test client. The judge of safety is the independent checker
(benchmarks/independent_check.py) over every joint state the client heard after the
obstacle was published. Every bound on time is a liveness bound.
"""

from __future__ import annotations

import threading
import time

from action_msgs.msg import GoalStatus
import numpy as np
import pytest
from support.replanning import (
    OBSTACLE,
    replanning_goal,
    start_goal,
    states_since,
    STOP_START_TOLERANCE,
    TARGET,
)
from support.ros_checks import independent_violations
from support.ros_graph import RosGraph
from support.typed_goals import ready_client
from support.waiting import wait_for
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.ros.messages import conversions

pytestmark = pytest.mark.timeout(120)

ARM = TwoLinkArm()
CLEARANCE = 0.02                                           # config/planner.yaml
Q_TARGET = ARM.inverse(np.array(TARGET))
#: Link 1 must sweep over this point on any way from the start to the target (joint 1 goes
#: from 0.09 to 2.59 rad, through pi / 2, where link 1 covers x = 0, 0 < y < 1).
WALL = (0.0, 0.5)
#: Far below the paper's path.
ELSEWHERE = [(0.3, -1.8), (-0.4, -1.7)]
PLANNER = {'seed': 1, 'max_planning_time': 10.0}


def wait_for_progress(client: object, fraction: float) -> np.ndarray:
    """Wait until the arm has gone ``fraction`` of the way (joint 1) along the plan sent."""
    assert wait_for(lambda: client.trajectories), 'no trajectory was sent'
    plan = np.array([p.positions for p in client.trajectories[0].points])
    goal_q1 = plan[0, 0] + fraction * (plan[-1, 0] - plan[0, 0])
    assert wait_for(lambda: client.latest_state().position[0] >= goal_q1, 20.0)
    return plan


def test_an_obstacle_on_the_rest_of_the_path_stops_the_arm_which_replans_and_arrives(
        ros_graph: RosGraph) -> None:
    planner, arm, client, record = start_goal(ros_graph, PLANNER)
    plan = wait_for_progress(client, 0.25)
    # On the rest of the path: where the tip will be at two thirds of the plan.
    new = tuple(ARM.forward(plan[int(0.65 * len(plan))]))
    assert independent_violations(plan[int(0.5 * len(plan)):], [new], CLEARANCE) != (0, 0)
    published = time.monotonic()
    client.obstacles_publisher.publish(conversions.points_to_pose_array([OBSTACLE, new],
                                                                        'base_link'))
    status, result = record.result(60.0)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.outcome
    assert result.executed and result.replans >= 1
    assert np.max(np.abs(arm.state.q - Q_TARGET)) <= planner.settings.goal_tolerance
    # Safety: every state after the obstacle appeared keeps the clearance from both.
    states = states_since(client, published)
    assert len(states) > 100
    assert independent_violations(states, [OBSTACLE, new], CLEARANCE) == (0, 0)
    # The stop (stamped: it starts where the arm was), then the new plan, were sent.
    assert wait_for(lambda: len(client.trajectories) >= 3)
    stop = client.trajectories[1]
    assert stop.header.stamp.sec > 0 and list(stop.points[-1].velocities) == [0.0, 0.0]
    assert arm.rejected_count == 0
    assert record.feedbacks('REPLANNING')
    states = [f.state for f in record.feedbacks()]
    assert states.index('REPLANNING') > states.index('EXECUTING')
    [event] = planner.replan_events[-1:]
    assert event.kind == 'obstacles' and event.safe and event.outcome == 'SUCCEEDED'
    assert event.reaction_s >= 0.0 and event.replan_time_s > 0.0
    # The result is the plan executed last, from where the arm stopped.
    q = np.array([p.positions for p in result.trajectory.points])
    assert np.max(np.abs(q[0] - event.stop)) <= planner.settings.goal_tolerance
    assert independent_violations(q, [OBSTACLE, new], CLEARANCE) == (0, 0)


def test_an_obstacle_that_blocks_every_path_stops_the_arm_no_valid_path(
        ros_graph: RosGraph) -> None:
    ros_graph.planner(**PLANNER)
    arm = ros_graph.fake_arm(publish_rate=100.0, start_tolerance=STOP_START_TOLERANCE)
    client = ready_client(ros_graph, [OBSTACLE])
    record = client.send_goal(replanning_goal())
    wait_for_progress(client, 0.1)
    published = time.monotonic()
    client.obstacles_publisher.publish(conversions.points_to_pose_array([OBSTACLE, WALL],
                                                                        'base_link'))
    status, result = record.result(60.0)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.outcome.name == 'NO_VALID_PATH', result.outcome
    assert 'the arm stopped' in result.outcome.reason
    assert 'no collision-free path exists (proven' in result.outcome.reason
    assert not result.executed and result.replans == 1
    # The arm stays stopped, clear of the wall (the goal ends once it is within goal_tolerance
    # of the stop's end, at rest: the stop's last millimetres may still play).
    assert wait_for(lambda: not arm.playing, 5.0)
    rest = arm.state.q.copy()
    client.next_states(25)
    assert not arm.playing and np.max(np.abs(arm.state.q - rest)) == 0.0
    assert independent_violations(states_since(client, published), [OBSTACLE, WALL],
                                  CLEARANCE) == (0, 0)


def test_an_obstacle_elsewhere_does_not_replan(ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(**PLANNER)
    ros_graph.fake_arm(publish_rate=100.0, time_scale=2.0)
    client = ready_client(ros_graph, [OBSTACLE])
    record = client.send_goal(replanning_goal())
    plan = wait_for_progress(client, 0.2)
    assert independent_violations(plan, ELSEWHERE, 0.2) == (0, 0)  # far indeed
    client.obstacles_publisher.publish(conversions.points_to_pose_array(
        [OBSTACLE, *ELSEWHERE], 'base_link'))
    status, result = record.result(60.0)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.outcome
    assert result.executed and result.replans == 0
    assert len(client.trajectories) == 1 and not planner.replan_events
    assert not record.feedbacks('REPLANNING')


def test_a_storm_of_obstacle_messages_does_not_miss_the_goal(ros_graph: RosGraph) -> None:
    ros_graph.planner(**PLANNER)
    arm = ros_graph.fake_arm(publish_rate=100.0, time_scale=2.0)
    client = ready_client(ros_graph, [OBSTACLE])
    stop = threading.Event()
    sent = []

    def storm() -> None:  # 100 Hz, the far obstacles moving a little every time
        while not stop.is_set():
            shift = 0.05 * np.sin(len(sent) / 10.0)
            points = [OBSTACLE] + [(x + shift, y) for x, y in ELSEWHERE]
            client.obstacles_publisher.publish(
                conversions.points_to_pose_array(points, 'base_link'))
            sent.append(time.monotonic())
            time.sleep(0.01)

    thread = threading.Thread(target=storm, daemon=True)
    thread.start()
    try:
        cpu = time.process_time()
        status, result = client.send_goal(replanning_goal()).result(60.0)
        cpu = time.process_time() - cpu
    finally:
        stop.set()
        thread.join(5.0)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.outcome
    assert result.executed and result.replans == 0 and arm.rejected_count == 0
    assert len(sent) > 100
    print(f'storm: {len(sent)} obstacle messages, {cpu:.2f} s CPU of this process')


def test_an_arm_pushed_off_its_path_is_stopped_and_replans(ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(**PLANNER)
    # The stop of an arm off its path follows the arm's velocity, a straight line, while this
    # pushed arm goes on along a curve: taken up late (a loaded machine), the stop is some
    # millimetres off the arm, which joint_trajectory_controller accepts (it has no start
    # tolerance); so does the fake arm here.
    arm = ros_graph.fake_arm(publish_rate=100.0, start_tolerance=0.05)
    client = ready_client(ros_graph, [OBSTACLE])
    record = client.send_goal(replanning_goal())
    wait_for_progress(client, 0.3)
    arm.push(np.array([0.0, 0.1]))  # beyond max_tracking_error 0.05 rad
    status, result = record.result(60.0)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.outcome
    assert result.executed and result.replans == 1
    assert np.max(np.abs(arm.state.q - Q_TARGET)) <= planner.settings.goal_tolerance
    [event] = planner.replan_events
    assert event.kind == 'deviation' and not event.along and event.outcome == 'SUCCEEDED'


def test_without_replan_an_arm_pushed_off_its_path_is_control_failed(
        ros_graph: RosGraph) -> None:
    ros_graph.planner(**PLANNER)
    arm = ros_graph.fake_arm(publish_rate=100.0, time_scale=2.0)
    client = ready_client(ros_graph, [OBSTACLE])
    record = client.send_goal(replanning_goal(replan=False))
    wait_for_progress(client, 0.3)
    arm.push(np.array([0.0, 0.1]))
    status, result = record.result(60.0)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.outcome.name == 'CONTROL_FAILED'
    assert 'the arm left its trajectory' in result.outcome.reason
    assert 'max_tracking_error 0.05 rad' in result.outcome.reason
    assert result.replans == 0 and not result.executed


def test_with_max_replans_zero_a_blocked_path_stops_the_arm_and_ends_the_goal(
        ros_graph: RosGraph) -> None:
    ros_graph.planner(**PLANNER, max_replans=0)
    arm = ros_graph.fake_arm(publish_rate=100.0, start_tolerance=STOP_START_TOLERANCE)
    client = ready_client(ros_graph, [OBSTACLE])
    record = client.send_goal(replanning_goal())
    plan = wait_for_progress(client, 0.25)
    new = tuple(ARM.forward(plan[int(0.65 * len(plan))]))
    client.obstacles_publisher.publish(conversions.points_to_pose_array([OBSTACLE, new],
                                                                        'base_link'))
    status, result = record.result(60.0)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.outcome.name == 'NO_VALID_PATH'
    assert 'max_replans (0) replans were made already' in result.outcome.reason
    assert result.replans == 0 and not result.executed
    assert wait_for(lambda: not arm.playing, 5.0)  # at rest (within goal_tolerance) already
    assert len(client.trajectories) == 2  # the plan, the stop


def test_an_obstacle_on_the_arm_itself_is_control_failed_at_once(ros_graph: RosGraph) -> None:
    ros_graph.planner(**PLANNER)
    arm = ros_graph.fake_arm(publish_rate=100.0)
    client = ready_client(ros_graph, [OBSTACLE])
    record = client.send_goal(replanning_goal())
    wait_for_progress(client, 0.25)
    # On link 1, near the base, where the arm is now: it stays within the clearance of the
    # turning link for 0.2 s (0.1 m from the base at 1 rad/s), longer than the news takes.
    q = np.array(client.latest_state().position)
    on_arm = tuple(0.1 * ARM.joint_positions(q)[1])
    client.obstacles_publisher.publish(conversions.points_to_pose_array([OBSTACLE, on_arm],
                                                                        'base_link'))
    status, result = record.result(60.0)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.outcome.name == 'CONTROL_FAILED'
    assert 'within the clearance of the arm: the arm was stopped' in result.outcome.reason
    assert result.replans == 0
    # The stop was sent all the same, and the arm comes to rest.
    assert wait_for(lambda: len(client.trajectories) == 2)
    assert wait_for(lambda: not arm.playing, 5.0)
