"""
Reliability of the ROS layer: bad input on every entry point, faults, and a short load.

The input-validation matrix of issue 6 for the graph (what test_ros_planner_node.py,
test_ros_integration.py and test_ros_fake_arm.py already cover is not repeated): each
subscribed topic (obstacles, start_pose, target_pose, joint_states), both services, parameters
at start-up and through the set_parameters service, and trajectories sent to the fake arm.
Every case gets a clear outcome and the node goes on serving. Then faults: the fake arm
restarted mid-trajectory, the planner restarted, a client that goes away mid-call, plans past
their max_planning_time; and the short version of the load script (``benchmarks.load.run``).
Every expected outcome is pinned: the GA is seeded, and where a budget cuts a search short its
first generation already holds a collision-free path (or the scene has none at all).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Callable

from geometry_msgs.msg import PoseArray
from nav_msgs.srv import GetPlan
import numpy as np
from numpy.testing import assert_allclose
import pytest
from rclpy.context import Context
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from support.ros_checks import independent_violations
from support.ros_graph import config_file, LATCHED, RosGraph, TestClient
from support.waiting import quiet, wait_for
from trajectory_msgs.msg import JointTrajectory
from trajga_ros.core.timing import time_parameterise
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.ros.fake_arm.fake_arm_node import FakeArmNode
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.planner.planner_node import EXECUTOR_THREADS, PlannerNode
from trajga_ros.ros.support.node_support import ConfigurationError

from benchmarks.load import run as load

pytestmark = pytest.mark.timeout(90)

START, TARGET, OBSTACLE = (1.7, 0.8), (-1.8, 0.2), (-0.2, 1.5)
NAMES = ['joint1', 'joint2']
ARM = TwoLinkArm()
CLEARANCE = 0.02                                     # config/planner.yaml
Q0 = np.array([0.08996508463129005, 0.6997549963688924])  # config/fake_arm.yaml: the start
Q_TARGET = ARM.inverse(np.array(TARGET))
#: Small GA settings: these tests are about answers, not the quality of plans.
QUICK = {'seed': 1, 'generations': 30}
#: Runs until preempted or its max_planning_time (no stagnation stop).
ENDLESS = {'seed': 1, 'generations': 10**8, 'stagnation_generations': 0}


def pose_array(points: Any, frame_id: str = 'base_link') -> PoseArray:
    return conversions.points_to_pose_array(np.asarray(points, dtype=float).reshape(-1, 2),
                                            frame_id)


def latest(client: TestClient) -> tuple[str, str]:
    """Call plan_latest; return its outcome and its message."""
    response = client.call(client.latest_client, Trigger.Request())
    outcome = response.message.split(':', 1)[0]
    assert response.success == (outcome == 'SUCCEEDED'), response.message
    return outcome, response.message


def publish_joint_state(client: TestClient, publisher: Any, msg: JointState) -> None:
    """Publish a joint state until the planner has it (it subscribes best effort)."""
    client.publish(publisher, msg)


def below_axis_obstacles(count: int, seed: int = 6) -> np.ndarray:
    """Point obstacles (m) within reach but below the x axis, away from the paper's paths."""
    rng = np.random.default_rng(seed)
    radii = rng.uniform(0.2, 1.95, count)
    angles = rng.uniform(math.radians(200), math.radians(340), count)
    return np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)


def check_published_plan(client: TestClient, obstacles: Any) -> np.ndarray:
    """Check the last published trajectory: START to TARGET, collision-free (independent)."""
    assert wait_for(lambda: client.trajectories)
    with client.lock:
        msg = client.trajectories[-1]
    q = np.array([point.positions for point in msg.points])
    assert_allclose(ARM.forward(q[[0, -1]]), [START, TARGET], atol=1e-9)
    assert independent_violations(q, obstacles, CLEARANCE) == (0, 0)
    return q


# --- the subscribed topics --------------------------------------------------------------------

def obstacle_cases() -> list[tuple[str, PoseArray, str, str]]:
    nan_orientation = pose_array([OBSTACLE])
    nan_orientation.poses[0].orientation.w = math.nan
    on_link_1 = ARM.joint_positions(Q0)[1] / 2  # the middle of link 1 at the start
    return [
        ('nan', pose_array([OBSTACLE, (math.nan, 1.0)]), 'INVALID_INPUT',
         'obstacles: obstacle 1 has a non-finite value'),
        ('inf', pose_array([(0.3, math.inf)]), 'INVALID_INPUT', 'obstacle 0 has a non-finite'),
        ('nan_orientation', nan_orientation, 'INVALID_INPUT', 'obstacle 0 has a non-finite'),
        ('frame_with_a_leading_slash', pose_array([OBSTACLE], '/base_link'), 'SUCCEEDED', ''),
        ('empty', PoseArray(), 'SUCCEEDED', ''),
        ('on_link_1_at_the_start', pose_array([on_link_1]), 'START_IN_COLLISION',
         'within the clearance'),
        ('at_the_target', pose_array([TARGET]), 'GOAL_IN_COLLISION', 'within the clearance'),
        ('10000_beyond_the_reach', pose_array(np.concatenate([
            [OBSTACLE], 3.0 * np.stack([np.cos(a := np.linspace(0, 6.28, 10_000)),
                                        np.sin(a)], axis=1)])), 'SUCCEEDED', ''),
    ]


def test_bad_obstacle_messages_get_a_clear_outcome_and_the_node_goes_on(
        ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(**QUICK)
    client = ros_graph.client()

    def received(count: int) -> bool:
        latest = planner._path.inputs.snapshot().obstacles
        return latest is not None and len(latest.poses) == count

    for name, msg, outcome, words in obstacle_cases():
        client.publish(client.obstacles_publisher, msg)
        if len(msg.poses) > 1000:  # 560 kB on the wire: wait until the planner has it
            assert wait_for(lambda: received(len(msg.poses))), name
        path, status = client.plan(TARGET, start=START)
        assert status['outcome'] == outcome, (name, status)
        assert words in status['reason'], (name, status['reason'])
        assert bool(path.poses) == (outcome == 'SUCCEEDED'), name
        if name.startswith('10000'):
            assert status['obstacles'] == '10001'
    client.set_obstacles([OBSTACLE])
    _, status = client.plan(TARGET, start=START)
    assert status['outcome'] == 'SUCCEEDED', status


def test_bad_start_and_target_poses_get_a_clear_outcome_and_the_node_goes_on(
        ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    client = ros_graph.client()
    client.set_obstacles([OBSTACLE])
    nan_orientation = conversions.pose_stamped(TARGET, 'base_link')
    nan_orientation.pose.orientation.x = math.nan
    cases = [
        ('start_wrong_frame', conversions.pose_stamped(START, 'map'), None, 'INVALID_INPUT',
         "start_pose is in frame 'map'"),
        ('target_wrong_frame', None, conversions.pose_stamped(TARGET, 'odom'), 'INVALID_INPUT',
         "target_pose is in frame 'odom'"),
        ('start_nan', conversions.pose_stamped((math.nan, 0.8), 'base_link'), None,
         'INVALID_INPUT', 'start_pose has a non-finite value'),
        ('target_nan_orientation', None, nan_orientation, 'INVALID_INPUT',
         'target_pose has a non-finite value'),
        ('start_beyond_the_reach', conversions.pose_stamped((2.5, 0.0), 'base_link'), None,
         'START_UNREACHABLE', 'outside the reachable annulus'),
        ('start_outside_the_joint_limits', conversions.pose_stamped((1.7, -0.8), 'base_link'),
         None, 'START_UNREACHABLE', 'outside the joint limits'),
        ('target_beyond_the_reach', None, conversions.pose_stamped((0.0, 2.5), 'base_link'),
         'GOAL_UNREACHABLE', 'outside the reachable annulus'),
        ('target_on_the_obstacle', None, conversions.pose_stamped(OBSTACLE, 'base_link'),
         'GOAL_IN_COLLISION', 'within the clearance'),
        ('start_equals_target', conversions.pose_stamped(TARGET, 'base_link'),
         conversions.pose_stamped(TARGET, 'base_link'), 'SUCCEEDED', 'cost 0.00 deg'),
    ]
    good_start = conversions.pose_stamped(START, 'base_link')
    good_target = conversions.pose_stamped(TARGET, '/base_link')  # a leading slash is fine
    for name, start, target, outcome, words in cases:
        client.publish(client.start_publisher, start or good_start)
        client.publish(client.target_publisher, target or good_target)
        got, message = latest(client)
        assert got == outcome and words in message, (name, message)
    client.publish(client.start_publisher, good_start)
    client.publish(client.target_publisher, good_target)
    assert latest(client)[0] == 'SUCCEEDED'


def test_bad_plan_requests_get_a_clear_outcome_and_the_node_goes_on(
        ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    arm = ros_graph.fake_arm(time_scale=10.0, publish_rate=100.0)
    client = ros_graph.client()
    client.set_obstacles([OBSTACLE])
    assert wait_for(client.latest_state)

    def request(goal: Any, start: Any = START, goal_frame: str = 'base_link',
                start_frame: str = 'base_link') -> GetPlan.Request:
        msg = client.plan_request(goal, None, goal_frame)
        if start is not None:
            msg.start = conversions.pose_stamped(start, start_frame)
        return msg

    inf_z = request(TARGET)
    inf_z.goal.pose.position.z = math.inf
    nan_start = request(TARGET)
    nan_start.start.pose.orientation.w = math.nan
    cases = [
        ('goal_inf_z', inf_z, 'INVALID_INPUT', 'goal has a non-finite value'),
        ('start_nan_orientation', nan_start, 'INVALID_INPUT', 'start has a non-finite value'),
        ('start_wrong_frame', request(TARGET, start_frame='odom'), 'INVALID_INPUT',
         "start is in frame 'odom'"),
        ('start_beyond_the_reach', request(TARGET, start=(0.0, -2.5)), 'START_UNREACHABLE', ''),
        ('goal_in_the_base_frame_by_default', request(TARGET, goal_frame=''), 'SUCCEEDED', ''),
    ]
    for name, msg, outcome, words in cases:
        response = client.call(client.plan_client, msg)
        status = client.status_for(msg)
        assert status['outcome'] == outcome and words in status['reason'], (name, status)
        assert bool(response.plan.poses) == (outcome == 'SUCCEEDED'), name
    # The success above moved the arm to the target. A goal where the arm already is, from
    # its own state: a one-point plan, which the arm accepts and holds.
    assert wait_for(lambda: arm.accepted_count == 1 and not arm.playing), arm.last_rejection
    here = arm.state.q
    trajectories = len(client.trajectories)
    msg = request(ARM.forward(here), start=None)
    response = client.call(client.plan_client, msg)
    status = client.status_for(msg)
    assert status['outcome'] == 'SUCCEEDED' and status['cost_deg'] == '0.0000', status
    assert len(response.plan.poses) == 1 and status['trajectory_points'] == '1'
    assert wait_for(lambda: len(client.trajectories) > trajectories)
    assert wait_for(lambda: arm.accepted_count == 2), arm.last_rejection
    assert arm.rejected_count == 0
    assert_allclose(arm.state.q, here, atol=1e-9)


def test_bad_joint_states_get_a_clear_outcome_and_the_node_goes_on(ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    client = ros_graph.client()
    client.set_obstacles([OBSTACLE])
    publisher = client.create_publisher(JointState, 'joint_states', 10)
    mismatched = conversions.joint_state(NAMES, Q0)
    mismatched.position = [Q0[0]]
    extra_velocity = conversions.joint_state(NAMES, Q0, [0.0, 0.0])
    extra_velocity.velocity = [0.0, 0.0, 0.0]
    cases = [
        ('nan', conversions.joint_state(NAMES, [math.nan, 0.7]), 'INVALID_INPUT',
         'joint_states cannot be used: the joint state has non-finite positions'),
        ('inf', conversions.joint_state(NAMES, [0.1, -math.inf]), 'INVALID_INPUT',
         'non-finite positions'),
        ('empty', JointState(), 'INVALID_INPUT', "lacks joint(s) ['joint1', 'joint2']"),
        ('positions_fewer_than_names', mismatched, 'INVALID_INPUT', '2 names but 1 positions'),
        ('velocities_more_than_names', extra_velocity, 'INVALID_INPUT', '3 velocities'),
        ('duplicate_name', conversions.joint_state(['joint1', 'joint1'], Q0), 'INVALID_INPUT',
         'more than once'),
        ('outside_the_joint_limits', conversions.joint_state(NAMES, [-0.5, 0.7]),
         'START_UNREACHABLE', 'outside the joint limits'),
        # Other joints in the message and another order are fine (a robot has more joints).
        ('more_joints_another_order', conversions.joint_state(['gripper', 'joint2', 'joint1'],
                                                              [0.3, Q0[1], Q0[0]]),
         'SUCCEEDED', ''),
    ]
    for name, msg, outcome, words in cases:
        publish_joint_state(client, publisher, msg)
        path, status = client.plan(TARGET)  # from the arm's state
        assert status['outcome'] == outcome and words in status['reason'], (name, status)
        assert status['start_source'] == 'joint_states', name
        assert bool(path.poses) == (outcome == 'SUCCEEDED'), name


# --- parameters -----------------------------------------------------------------------------

REFUSED_CHANGES = [
    ('clearance', math.nan, 'out of range'),
    ('clearance', math.inf, 'out of range'),
    ('max_planning_time', math.nan, 'out of range'),
    ('max_planning_time', 0.0, 'max_planning_time'),
    ('mu', math.nan, 'out of range'),
    ('link_lengths', [], 'type'),
    ('link_lengths', [0.0, 1.0], 'link_lengths[0] must be a finite number > 0, got 0.0'),
    ('link_lengths', [1.0, -1.0], 'link_lengths[1] must be a finite number > 0, got -1.0'),
    ('link_lengths', [math.inf, 1.0], 'link_lengths[0] must be a finite number > 0, got inf'),
    ('joint_limits_lower', [math.nan, 0.0], 'joint_limits_lower[0] must be a finite number'),
    ('joint_limits_upper', [-1.0, math.pi],
     'joint_limits_lower[0], joint_limits_upper[0] must have lower < upper'),
    ('max_velocity', [], 'type'),
    ('max_acceleration', [math.nan], 'max_acceleration must be a finite number > 0, got nan'),
    ('joint_names', [], 'type'),
    ('frame_id', '', "frame_id must be a non-empty string, got ''"),
    ('interior_points', -1, 'out of range'),
    ('population_size', 2, "elitism must be an integer in 0..1 (the value of preset 'default')"),
    ('bits', 31, 'out of range'),
    ('generations', -1, 'out of range'),
    ('steps', 0, 'out of range'),
]


def test_bad_parameter_changes_are_refused_and_extremes_are_planned(
        ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(**QUICK)
    client = ros_graph.client()
    client.set_obstacles([OBSTACLE])
    parameters = AsyncParameterClient(client, 'trajga_planner')
    assert parameters.wait_for_services(timeout_sec=10.0)

    def set_parameter(name: str, value: Any) -> Any:
        return client.result(parameters.set_parameters([Parameter(name, value=value)]))\
            .results[0]

    before = planner.settings
    for name, value, words in REFUSED_CHANGES:
        result = set_parameter(name, value)
        assert not result.successful, (name, value)
        assert words in result.reason, (name, value, result.reason)
    assert planner.settings == before
    # Accepted extremes: every one is planned and answered, with the outcome of its seed.
    accepted = [
        # The direct path (k = 0) and 1-bit genes (interior points at the box's corners) hit
        # the obstacle; the joint-space search finds a certified path all the same.
        ('interior_points', 0, 'SUCCEEDED', ''),
        ('bits', 1, 'SUCCEEDED', ''),
        ('bits', 30, 'SUCCEEDED', ''),
        ('generations', 1, 'SUCCEEDED', ''),           # seed 1's first generation has a path
        ('generations', 0, 'SUCCEEDED', ''),           # 0 takes the preset's (100)
        ('population_size', 3, 'SUCCEEDED', ''),
        ('frame_id', '/base_link', 'SUCCEEDED', ''),   # the leading slash is dropped
        # The budget ends the search after its first generation, which has a path.
        ('max_planning_time', 1e-9, 'SUCCEEDED', 'best collision-free path found so far'),
    ]
    for name, value, outcome, note in accepted:
        default = planner.get_parameter(name).value
        assert set_parameter(name, value).successful, (name, value)
        with client.lock:
            client.trajectories.clear()
        path, status = client.plan(TARGET, start=START)
        assert status['outcome'] == outcome, (name, value, status)
        assert note in status['note'], (name, value, status)
        if outcome == 'SUCCEEDED':
            assert path.header.frame_id == 'base_link'
            check_published_plan(client, [OBSTACLE])
        else:
            assert not path.poses and status['reason'], (name, value, status)
        assert set_parameter(name, default).successful, (name, default)
    assert planner.settings.ga == before.ga
    _, status = client.plan(TARGET, start=START)
    assert status['outcome'] == 'SUCCEEDED', status


@pytest.mark.parametrize(('name', 'value'), [
    ('link_lengths', [0.0, 1.0]), ('link_lengths', [-1.0, 1.0]), ('link_lengths', []),
    ('joint_limits_lower', [math.pi, 0.0]), ('population_size', 1), ('bits', 31),
    ('frame_id', ''), ('max_planning_time', math.inf), ('generations', -1),
])
def test_a_planner_with_a_bad_start_up_parameter_refuses_to_start(
        ros_context: Context, name: str, value: Any) -> None:
    with pytest.raises(ConfigurationError):
        PlannerNode(context=ros_context, parameter_overrides=[Parameter(name, value=value)])


@pytest.mark.parametrize(('name', 'value'), [
    ('interior_points', 0), ('bits', 1), ('bits', 30), ('generations', 0), ('generations', 1),
    ('population_size', 3),
])
def test_a_planner_starts_with_extreme_but_valid_parameters(ros_context: Context, name: str,
                                                            value: Any) -> None:
    node = PlannerNode(context=ros_context, parameter_overrides=[Parameter(name, value=value)])
    try:
        assert node.get_parameter(name).value == value
    finally:
        node.destroy_node()


def test_bad_fake_arm_parameters_are_refused(ros_graph: RosGraph) -> None:
    for name, value in (('publish_rate', 0.0), ('time_scale', math.nan),
                        ('initial_positions', [0.0]), ('initial_positions', [math.inf, 0.0]),
                        ('start_tolerance', -1.0)):
        with pytest.raises(ConfigurationError):
            FakeArmNode(context=ros_graph.context,
                        parameter_overrides=[Parameter(name, value=value)])
    arm = ros_graph.fake_arm()
    for name, value in (('time_scale', math.nan), ('time_scale', math.inf),
                        ('time_scale', -1.0), ('publish_rate', math.nan),
                        ('publish_rate', 0.0), ('start_tolerance', math.nan),
                        ('start_tolerance', -0.1), ('initial_positions', [0.0, 0.0])):
        [result] = arm.set_parameters([Parameter(name, value=value)])
        assert not result.successful, (name, value)
    client = ros_graph.client()
    assert wait_for(client.latest_state)  # still publishing
    assert_allclose(arm.state.q, Q0)


# --- trajectories sent to the fake arm --------------------------------------------------------

def command(q_from: Any, q_to: Any, points: int = 12) -> JointTrajectory:
    path = np.linspace(np.asarray(q_from, dtype=float), np.asarray(q_to, dtype=float), points)
    return conversions.trajectory_to_msg(time_parameterise(path, 1.0, 2.0), NAMES)


def test_more_bad_trajectories_are_refused_and_extremes_are_played(ros_graph: RosGraph) -> None:
    arm = ros_graph.fake_arm(time_scale=10.0, publish_rate=100.0)
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    inf_velocity = command(Q0, Q0 + 0.3)
    inf_velocity.points[2].velocities = [math.inf, 0.0]
    negative_time = command(Q0, Q0 + 0.3)
    negative_time.points[0].time_from_start.sec = -1
    duplicate = command(Q0, Q0 + 0.3)
    duplicate.joint_names = ['joint1', 'joint1']
    far_single = JointTrajectory(joint_names=NAMES, points=command(Q0 + 0.5, Q0 + 0.5).points[:1])
    refused = [('inf_velocity', inf_velocity, 'non-finite velocities'),
               ('negative_time', negative_time, 'negative'),
               ('duplicate_joint', duplicate, 'more than once'),
               ('single_point_far_away', far_single, 'start_tolerance')]
    for count, (name, msg, words) in enumerate(refused, start=1):
        client.publish(client.trajectory_publisher, msg, subscribers=2)
        assert wait_for(lambda: arm.rejected_count == count), name
        assert words in arm.last_rejection, (name, arm.last_rejection)
        assert not arm.playing
        assert_allclose(arm.state.q, Q0, atol=0.0, err_msg=name)
    # A single point at t = 0 on the current state (a plan from start to start) is held.
    single = JointTrajectory(joint_names=NAMES, points=command(Q0, Q0).points[:1])
    client.publish(client.trajectory_publisher, single, subscribers=2)
    assert wait_for(lambda: arm.accepted_count == 1)
    assert_allclose(arm.state.q, Q0, atol=1e-12)
    # 10,000 points: validated and played like any other.
    target = Q0 + np.array([0.4, 0.2])
    client.publish(client.trajectory_publisher, command(Q0, target, 10_000), subscribers=2)
    assert wait_for(lambda: arm.accepted_count == 2), arm.last_rejection
    assert wait_for(lambda: np.max(np.abs(np.array(client.latest_state().position) - target))
                    < 1e-9, timeout=20.0)


# --- faults -----------------------------------------------------------------------------------

ARM_ARGS = ('--ros-args', '--params-file', config_file('fake_arm.yaml'), '-p',
            'publish_rate:=100.0')
#: The restart test is about what a new planner replays and latches, not about stale states: a
#: planner process that comes up on a busy machine may go seconds between the arm's states.
PLANNER_ARGS = ('--ros-args', '--params-file', config_file('planner.yaml'), '-p', 'seed:=2',
                '-p', 'max_joint_state_age:=0.0')


def positions_since(client: TestClient, since: int) -> np.ndarray:
    with client.lock:
        return np.array([msg.position for _, msg in client.joint_states[since:]])


def test_the_fake_arm_restarted_mid_trajectory(ros_graph: RosGraph,
                                               node_processes: Callable[..., Any]) -> None:
    ros_graph.planner(seed=2)
    client = ros_graph.client()
    first = node_processes('fake_arm_node', *ARM_ARGS)  # real time: the plan takes seconds
    assert wait_for(client.latest_state, 20.0), first.output()
    client.set_obstacles([OBSTACLE])
    _, status = client.plan(TARGET)
    assert status['outcome'] == 'SUCCEEDED', status
    assert wait_for(lambda: np.max(np.abs(np.array(client.latest_state().position) - Q0)) > 0.2)
    first.process.kill()  # a crash, mid-trajectory
    first.process.wait(10.0)
    quiet()  # states it sent before it died may still be on their way
    with client.lock:
        client.joint_states.clear()
    second = node_processes('fake_arm_node', *ARM_ARGS, '-p', 'time_scale:=10.0')
    assert wait_for(client.latest_state, 20.0), second.output()
    client.next_states(10)
    # It starts at its initial positions and stays there: nothing replays the old command.
    restarted = positions_since(client, 0)
    assert_allclose(restarted, np.broadcast_to(Q0, restarted.shape), atol=0.0)
    assert len(client.trajectories) == 1
    # The planner plans from the new state, and the new arm executes it around the obstacle.
    since = len(restarted)
    path, status = client.plan(TARGET)
    assert status['outcome'] == 'SUCCEEDED' and status['start'] == '(1.700, 0.800)', status
    assert wait_for(lambda: np.max(np.abs(np.array(client.latest_state().position) - Q_TARGET))
                    < 1e-3, 15.0), second.output()
    executed = positions_since(client, since)
    assert independent_violations(executed, [OBSTACLE], CLEARANCE - 1e-3) == (0, 0)
    assert second.stop() == 0, second.output()
    assert 'playing a trajectory' in second.output()


def wait_until_the_planner_hears_the_arm(arm: Any, client: TestClient) -> None:
    """
    Wait until a planner process started just now receives the arm's ``joint_states``.

    Its subscription has matched the arm's publisher (the client is the other subscriber), and
    the arm has published a few states since, which the client received: a request sent then
    finds a fresh state, however slowly the new process came up.
    """
    assert wait_for(lambda: arm._publisher.get_subscription_count() >= 2, 20.0), \
        "the planner never subscribed the arm's joint_states"
    client.next_states(5)


def test_a_restarted_planner_replays_no_command_and_latches_its_last_path(
        ros_graph: RosGraph, node_processes: Callable[..., Any]) -> None:
    arm = ros_graph.fake_arm(time_scale=10.0, publish_rate=100.0)
    client = ros_graph.client()
    first = node_processes('planner_node', *PLANNER_ARGS)
    wait_until_the_planner_hears_the_arm(arm, client)
    client.set_obstacles([OBSTACLE])
    _, status = client.plan(TARGET)
    assert status['outcome'] == 'SUCCEEDED', status
    assert wait_for(lambda: np.max(np.abs(arm.state.q - Q_TARGET)) < 1e-9)
    assert arm.accepted_count == 1
    assert first.stop() == 0, first.output()

    second = node_processes('planner_node', *PLANNER_ARGS)
    assert wait_for(lambda: client.obstacles_publisher.get_subscription_count() >= 1, 20.0)
    wait_until_the_planner_hears_the_arm(arm, client)
    late = ros_graph.client('late_joiner')
    quiet()
    # Nothing is replayed to the arm, nor to anyone who joins late: joint_trajectory is
    # volatile. The first planner's latched path went with it: the second has none yet.
    assert (arm.accepted_count, arm.rejected_count) == (1, 0)
    assert not late.trajectories and not late.paths
    # Its inputs start empty too: the obstacles are sent again, then it plans from the arm.
    client.set_obstacles([OBSTACLE])
    path, status = client.plan(START)
    assert status['outcome'] == 'SUCCEEDED' and status['obstacles'] == '1', status
    assert wait_for(lambda: arm.accepted_count == 2) and arm.rejected_count == 0
    # A subscriber that joins now gets the last path (transient_local, depth 1), only it.
    later = ros_graph.client('later_joiner')
    assert wait_for(lambda: later.paths)
    quiet()
    [msg] = later.paths
    assert_allclose(conversions.path_to_points(msg), conversions.path_to_points(path))
    assert not later.trajectories
    assert second.stop() == 0, second.output()


def test_a_latched_obstacle_list_reaches_a_running_planner_but_is_not_replayed_to_a_late_one(
        ros_graph: RosGraph) -> None:
    # obstacles is subscribed reliable and volatile: a latched publisher matches it (no QoS
    # warning) and its lists reach the planner, but one published before the planner started
    # is not replayed: the scene is published again after a (re)start.
    client = ros_graph.client()
    publisher = client.create_publisher(PoseArray, 'obstacles', LATCHED)
    publisher.publish(pose_array([OBSTACLE, (0.0, 0.5)]))  # a blocked scene, before the planner
    ros_graph.planner(seed=2)
    assert wait_for(lambda: publisher.get_subscription_count() >= 1)
    quiet()  # a latched scene would have been replayed by then
    _, status = client.plan(TARGET, start=START)
    assert status['outcome'] == 'SUCCEEDED' and status['obstacles'] == '0', status
    client.publish(publisher, pose_array([OBSTACLE]))
    with client.lock:
        client.trajectories.clear()
    _, status = client.plan(TARGET, start=START)
    assert status['outcome'] == 'SUCCEEDED' and status['obstacles'] == '1', status
    check_published_plan(client, [OBSTACLE])


#: A client that sends one GetPlan request (goal stamped 4242 ns) and waits to be stopped.
VANISHING_CLIENT = """
import time
from nav_msgs.srv import GetPlan
import rclpy
from trajga_ros.ros.messages import conversions
rclpy.init()
node = rclpy.create_node('vanishing_client')
client = node.create_client(GetPlan, 'plan')
assert client.wait_for_service(timeout_sec=20.0)
request = GetPlan.Request()
request.goal = conversions.pose_stamped((-1.8, 0.2), 'base_link',
                                        conversions.time_from_nanoseconds(4242))
request.start = conversions.pose_stamped((1.7, 0.8), 'base_link')
client.call_async(request)
print('sent', flush=True)
try:
    time.sleep(60.0)
finally:
    node.destroy_node()
    rclpy.try_shutdown()
"""


@pytest.mark.parametrize('how', ['killed', 'interrupted'])
def test_a_client_that_goes_away_mid_call(ros_graph: RosGraph,
                                          node_processes: Callable[..., Any], how: str) -> None:
    planner = ros_graph.planner(max_planning_time=1.0, **ENDLESS)
    client = ros_graph.client()
    client.set_obstacles([OBSTACLE])
    caller = node_processes('python', '-c', VANISHING_CLIENT)
    assert wait_for(lambda: planner.planning, 30.0), caller.output()
    if how == 'killed':
        caller.process.kill()
        caller.process.wait(10.0)
    else:
        caller.stop()
    # The plan runs to its budget; its answer finds nobody; the node goes on.
    assert wait_for(lambda: not planner.planning, 10.0)
    gone = GetPlan.Request()
    gone.goal.header.stamp = conversions.time_from_nanoseconds(4242)
    status = client.status_for(gone)
    assert status['outcome'] == 'SUCCEEDED' and 'best collision-free path' in status['note']
    assert ros_graph.thread.is_alive()
    assert planner.set_parameters([Parameter('generations', value=30)])[0].successful
    _, status = client.plan(TARGET, start=START)
    assert status['outcome'] == 'SUCCEEDED', status


def test_a_plan_past_its_budget_is_the_best_so_far_or_timed_out_never_colliding(
        ros_graph: RosGraph) -> None:
    """
    The paper's case, 10,000 more obstacles within reach (every one checked), a blocked scene.

    A search without an end stops at its 0.2 s budget. With these seeds the first generation
    already holds a collision-free path, so however few generations the machine manages, the
    answer is the best path so far; the blocked scene has none, so it is TIMED_OUT.
    """
    planner = ros_graph.planner(max_planning_time=0.2, **ENDLESS)
    client = ros_graph.client()
    crowd = np.concatenate([[OBSTACLE], below_axis_obstacles(10_000)])
    blocked = [OBSTACLE, (0.0, 0.5)]  # link 1 cannot sweep theta1 = pi / 2
    for seed, obstacles, outcome in ((1, [OBSTACLE], 'SUCCEEDED'), (2, [OBSTACLE], 'SUCCEEDED'),
                                     (3, crowd, 'SUCCEEDED'), (4, blocked, 'TIMED_OUT')):
        assert planner.set_parameters([Parameter('seed', value=seed)])[0].successful
        client.set_obstacles(obstacles)  # stored by the planner when it returns
        with client.lock:
            client.trajectories.clear()
        path, status = client.plan(TARGET, start=START)
        assert status['obstacles'] == str(len(obstacles))
        assert status['outcome'] == outcome, (seed, status)
        if outcome == 'SUCCEEDED':
            assert 'best collision-free path found so far' in status['note'], status
            check_published_plan(client, obstacles)
            assert_allclose(conversions.path_to_points(path)[-1], TARGET, atol=1e-9)
        else:
            assert not path.poses and 'max_planning_time 0.2 s' in status['reason']
            quiet()
            assert not client.trajectories


# --- load -------------------------------------------------------------------------------------

def test_a_short_load_is_answered_and_the_node_goes_on(tmp_path: Path) -> None:
    """40 calls from 4 clients, new targets and obstacles every 10 ms; no time asserted."""
    report = load.run_load(calls=40, clients=4, period=0.01, seed=3, pause=0.05,
                           log_dir=tmp_path)
    summary = report.summary()
    print(summary)
    assert not report.problems, summary
    assert len(report.answered) == 40 and not report.hung, summary
    assert not report.unclear, summary
    assert report.final == 'SUCCEEDED' and report.node_alive, summary
    # Grossly bounded: the threads are the executor's pool and the worker, not one per call.
    idle_rss, idle_threads = report.idle
    last = report.window(first=False)
    assert max(call.threads for call in last) <= idle_threads + EXECUTOR_THREADS + 4, summary
    assert max(call.rss_kb for call in last) < idle_rss + 500 * 1024, summary
