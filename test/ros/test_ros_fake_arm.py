"""Tests of the fake arm node: playback like joint_trajectory_controller, refusals, parameters."""

from __future__ import annotations

import math
import time

import numpy as np
from numpy.testing import assert_allclose
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from std_msgs.msg import String
from support.ros_graph import LATCHED, RosGraph, TestClient
from support.urdfs import other_arm_urdf, shipped_urdf
from support.waiting import wait_for
from trajectory_msgs.msg import JointTrajectory
from trajga_ros.control.playback import JointSample, Playback
from trajga_ros.control.replan_brake import braking_along, path_rate
from trajga_ros.control.replan_curve import ControllerCurve, locate
from trajga_ros.core.timing import time_parameterise
from trajga_ros.io.paths import config_path
from trajga_ros.ros.execution.replan_stop import locate_time
from trajga_ros.ros.fake_arm.fake_arm_node import FakeArmNode
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.support.node_support import ConfigurationError

pytestmark = pytest.mark.timeout(60)

NAMES = ['joint1', 'joint2']
#: initial_positions of config/fake_arm.yaml: the paper's start.
Q0 = np.array([0.08996508463129005, 0.6997549963688924])


def command(q_from: np.ndarray, q_to: np.ndarray, names: list[str] = NAMES,
            max_velocity: float = 1.0) -> JointTrajectory:
    """Build a rest-to-rest trajectory along a straight joint-space line."""
    path = np.linspace(q_from, q_to, 12)
    return conversions.trajectory_to_msg(time_parameterise(path, max_velocity, 2.0), names)


def positions(client: TestClient) -> np.ndarray:
    state = client.latest_state()
    return np.array(state.position)


def send(client: TestClient, msg: JointTrajectory) -> None:
    # The client records joint_trajectory too: wait for its own subscription and the arm's.
    client.publish(client.trajectory_publisher, msg, subscribers=2)


def test_the_arm_plays_a_trajectory_and_holds_the_last_point(ros_graph: RosGraph) -> None:
    arm = ros_graph.fake_arm(time_scale=10.0, publish_rate=100.0)
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    assert_allclose(positions(client), Q0)
    target = np.array([0.9, 1.4])
    msg = command(Q0, target)
    duration = conversions.seconds_from_duration(msg.points[-1].time_from_start)
    started = time.monotonic()
    send(client, msg)
    assert wait_for(lambda: np.max(np.abs(positions(client) - target)) < 1e-9)
    elapsed = time.monotonic() - started
    # Played ten times faster: not before half the scaled duration (load only slows things
    # down, so this bound is safe); on the arm's own clock, the states it stamped while moving
    # span a tenth of the duration (a busy machine samples fewer of them, not later).
    assert duration / 10.0 * 0.5 < elapsed
    with client.lock:
        states = [msg for _, msg in client.joint_states]
    q = np.array([s.position for s in states])
    stamps = np.array([conversions.nanoseconds_from_time(s.header.stamp) for s in states]) * 1e-9
    left = int(np.argmax(np.max(np.abs(q - Q0), axis=1) > 0.0))
    arrived = int(np.argmax(np.max(np.abs(q - target), axis=1) < 1e-9))
    assert stamps[arrived] - stamps[left] <= duration / 10.0 + 0.05
    speeds = np.array([np.abs(s.velocity).max() for s in states])
    assert speeds.max() <= 1.0 * 1.02  # trajectory-time velocities, within the plan's limit
    assert speeds.max() > 0.5
    assert list(states[-1].name) == NAMES
    final = client.next_states()[-1]
    assert_allclose(final.position, target, atol=1e-12)
    assert_allclose(final.velocity, [0.0, 0.0])
    assert arm.accepted_count == 1 and arm.rejected_count == 0 and not arm.playing


def test_a_new_trajectory_replaces_the_playing_one_from_the_current_state(
        ros_graph: RosGraph) -> None:
    # The replacement's first point is 0.2 s ahead, so the arm moves there from wherever it is
    # when the message arrives (as joint_trajectory_controller does); the tolerance is wide
    # because the arm keeps moving while the test builds the message.
    arm = ros_graph.fake_arm(time_scale=1.0, publish_rate=100.0, start_tolerance=0.5)
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    send(client, command(Q0, np.array([1.2, 1.6]), max_velocity=1.0))
    assert arm.playing
    assert wait_for(lambda: np.max(np.abs(arm.state.q - Q0)) > 0.05)  # it is moving
    current = arm.state.q
    second = np.array([0.2, 0.3])
    replacement = command(current, second)
    for point in replacement.points:
        point.time_from_start = conversions.duration_from_seconds(
            conversions.seconds_from_duration(point.time_from_start) + 0.2)
    send(client, replacement)
    assert arm.accepted_count == 2, arm.last_rejection
    assert wait_for(lambda: np.max(np.abs(positions(client) - second)) < 1e-9, timeout=10.0)
    with client.lock:
        samples = [(msg.header.stamp, np.array(msg.position)) for _, msg in client.joint_states]
    steps = []
    for (stamp_a, q_a), (stamp_b, q_b) in zip(samples, samples[1:]):
        dt = (conversions.nanoseconds_from_time(stamp_b)
              - conversions.nanoseconds_from_time(stamp_a)) * 1e-9
        steps.append(np.max(np.abs(q_b - q_a)) / dt)
    # No jump: switching to the first point at once would move ~0.1 rad in one 10 ms sample.
    assert max(steps) < 4.0


def bad_commands() -> list[tuple[str, JointTrajectory, str]]:
    good = command(Q0, Q0 + 0.3)
    unknown = command(Q0, Q0 + 0.3, names=['joint1', 'elbow'])
    missing = JointTrajectory(joint_names=['joint1'], points=good.points[:2])
    for point in missing.points:
        point.positions = point.positions[:1]
        point.velocities, point.accelerations = [], []
    short = command(Q0, Q0 + 0.3)
    short.points[3].velocities = [0.0]
    unordered = command(Q0, Q0 + 0.3)
    unordered.points[4].time_from_start = unordered.points[2].time_from_start
    nan = command(Q0, Q0 + 0.3)
    nan.points[5].positions = [math.nan, 0.0]
    far = command(Q0 + 0.1, Q0 + 0.3)
    past = command(Q0, Q0 + 0.3)
    past.header.stamp.sec = 1  # 1970: it ended long ago
    return [('unknown joint', unknown, 'unknown joint'), ('missing joint', missing, 'lacks'),
            ('size', short, '1 velocities for 2 joints'),
            ('times', unordered, 'not strictly increasing'),
            ('nan', nan, 'non-finite positions'), ('far start', far, 'start_tolerance'),
            ('past', past, 'ended')]


def test_malformed_trajectories_are_refused_and_the_arm_keeps_its_state(
        ros_graph: RosGraph) -> None:
    arm = ros_graph.fake_arm(time_scale=10.0, publish_rate=100.0)
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    for rejected, (what, msg, words) in enumerate(bad_commands(), start=1):
        send(client, msg)
        assert wait_for(lambda: arm.rejected_count == rejected), what
        assert words in arm.last_rejection, (what, arm.last_rejection)
        assert not arm.playing
        assert_allclose(positions(client), Q0, atol=0.0, err_msg=what)
    assert arm.accepted_count == 0
    target = Q0 + 0.3
    send(client, command(Q0, target))
    assert wait_for(lambda: np.max(np.abs(positions(client) - target)) < 1e-9)


def test_permuted_joint_names_are_reordered(ros_graph: RosGraph) -> None:
    ros_graph.fake_arm(time_scale=10.0, publish_rate=100.0)
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    target = np.array([0.5, 1.0])
    send(client, command(Q0[::-1], target[::-1], names=NAMES[::-1]))
    assert wait_for(lambda: np.max(np.abs(positions(client) - target)) < 1e-9)


def test_an_empty_trajectory_stops_the_arm_where_it_is(ros_graph: RosGraph) -> None:
    arm = ros_graph.fake_arm(time_scale=1.0, publish_rate=100.0)
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    send(client, command(Q0, np.array([1.5, 1.5])))
    assert wait_for(lambda: np.max(np.abs(positions(client) - Q0)) > 0.05)  # on its way
    send(client, JointTrajectory(joint_names=NAMES))
    assert not arm.playing
    stopped = arm.state.q.copy()
    assert np.max(np.abs(stopped - Q0)) > 0.01
    # Once the states published before the stop are through, every state is the stop's.
    assert wait_for(lambda: np.max(np.abs(positions(client) - stopped)) < 1e-12)
    for state in client.next_states(5):
        assert_allclose(state.position, stopped, atol=1e-12)
        assert_allclose(state.velocity, [0.0, 0.0])


def test_parameters_are_validated(ros_graph: RosGraph) -> None:
    with pytest.raises(ConfigurationError):
        FakeArmNode(context=ros_graph.context,
                    parameter_overrides=[Parameter('initial_positions', value=[math.nan, 0.0])])
    with pytest.raises(ConfigurationError):
        FakeArmNode(context=ros_graph.context,
                    parameter_overrides=[Parameter('initial_positions', value=[0.0])])
    arm = ros_graph.fake_arm()
    assert_allclose(arm.state.q, Q0)  # from config/fake_arm.yaml
    [result] = arm.set_parameters([Parameter('joint_names', value=['a', 'b'])])
    assert not result.successful and 'read-only' in result.reason
    [result] = arm.set_parameters([Parameter('time_scale', value=0.0)])
    assert not result.successful
    assert arm.publish_period == pytest.approx(1.0 / 50.0)  # config/fake_arm.yaml
    [result] = arm.set_parameters([Parameter('publish_rate', value=200.0)])
    assert result.successful
    assert arm.publish_period == pytest.approx(1.0 / 200.0)  # the new rate is in force
    client = ros_graph.client()
    assert wait_for(lambda: len(client.joint_states) > 40, timeout=10.0)  # and it publishes


# --- robot_description -------------------------------------------------------------------------

def test_the_arm_publishes_its_urdf_latched_and_takes_its_joint_names(
        ros_graph: RosGraph) -> None:
    urdf = other_arm_urdf(0.8, 0.5, ('shoulder', 'elbow'))
    arm = ros_graph.fake_arm(robot_description=urdf, time_scale=10.0)
    # Subscribed after the arm published it: transient_local, as robot_state_publisher's.
    late = ros_graph.add(Node('late_joiner', context=ros_graph.context))
    received: list[String] = []
    late.create_subscription(String, 'robot_description', received.append, LATCHED)
    assert wait_for(lambda: received), 'robot_description is not latched'
    # A second late joiner's copy arrives after any second copy to the first would have.
    later: list[String] = []
    late.create_subscription(String, 'robot_description', later.append, LATCHED)
    assert wait_for(lambda: later), 'robot_description is not latched'
    assert [msg.data for msg in received] == [urdf]  # once
    [info] = late.get_publishers_info_by_topic('/robot_description')
    assert info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert info.qos_profile.reliability == ReliabilityPolicy.RELIABLE  # (depth is not shown)
    # The joints are the URDF's, in joint_states and for the trajectories it accepts.
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    assert list(client.latest_state().name) == ['shoulder', 'elbow']
    target = Q0 + 0.2
    send(client, command(Q0, target, names=['shoulder', 'elbow']))
    assert wait_for(lambda: np.max(np.abs(positions(client) - target)) < 1e-9)
    send(client, command(target, Q0))  # joint1, joint2: not this arm's joints
    assert wait_for(lambda: arm.rejected_count == 1)
    assert 'joint1' in arm.last_rejection
    [result] = arm.set_parameters([Parameter('robot_description', value='')])
    assert not result.successful and 'read-only' in result.reason


def test_without_robot_description_nothing_is_published_on_it(ros_graph: RosGraph) -> None:
    ros_graph.fake_arm()
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    assert client.count_publishers('/robot_description') == 0
    assert list(client.latest_state().name) == NAMES


@pytest.mark.parametrize('overrides, reason', [
    ({'robot_description': '<robot name="arm"/>'}, "robot_description refused: robot 'arm' has "
                                                   'no movable joint'),
    ({'robot_description': '<robot name="arm">'}, 'robot_description refused: URDF: not '
                                                  'well-formed XML'),
    ({'base_frame': 'base_link', 'tip_link': 'flange'}, "robot_description refused: no chain "
                                                        "from 'base_link' to tip link 'flange'"),
    ({'tip_link': 'tool0'}, 'base_frame and tip_link go together'),
    ({'joint_names': ['a', 'joint2']}, "joint_names ['a', 'joint2']: ['a'] are not movable "
                                       "joints of robot_description ['joint1', 'joint2']"),
    ({'initial_positions': [-1.0, 0.5]}, 'initial_positions outside the limits of '
                                         'robot_description: joint1 -1 outside [0, 3.14159]'),
    ({'initial_positions': [0.5]}, 'initial_positions must be a list of 2'),
])
def test_a_urdf_the_arm_cannot_stand_for_stops_it_at_start_up(
        ros_graph: RosGraph, overrides: dict[str, object], reason: str) -> None:
    given = {'robot_description': shipped_urdf(), **overrides}
    with pytest.raises(ConfigurationError) as refused:
        FakeArmNode(context=ros_graph.context,
                    parameter_overrides=[Parameter(k, value=v) for k, v in given.items()])
    assert reason in str(refused.value)


def test_a_trajectory_stamped_in_the_past_is_taken_up_mid_motion_where_it_is_now(
        ros_graph: RosGraph) -> None:
    # A stop sent mid-motion from the state the sender last heard (stamped with that state's
    # time): the arm has moved on since, beyond start_tolerance from its first point, and takes
    # the trajectory up where it is now, as joint_trajectory_controller samples it.
    arm = ros_graph.fake_arm(time_scale=1.0, publish_rate=100.0)
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    target = np.array([1.2, 1.6])
    first = command(Q0, target, max_velocity=1.0)
    send(client, first)
    assert wait_for(lambda: np.max(np.abs(arm.state.q - Q0)) > 0.2)  # moving, at speed
    heard = client.latest_state()
    # The planner's stop along the path from the heard state, stamped with its time.
    curve = ControllerCurve.build(conversions.trajectory_from_msg(first, NAMES), [1.0, 1.0])
    q_heard = np.array(heard.position)
    index, _ = locate(curve, q_heard)
    tau = locate_time(curve, q_heard, index)
    # The arm moves on, beyond start_tolerance from the first point of the stop.
    assert wait_for(lambda: np.max(np.abs(arm.state.q - q_heard)) > arm._settings.start_tolerance)
    age = (client.get_clock().now().nanoseconds
           - conversions.nanoseconds_from_time(heard.header.stamp)) * 1e-9
    stop = braking_along(curve, tau, [2.0, 2.0], path_rate(curve.sample(tau)[1], heard.velocity),
                         cruise=age + 0.02)
    rest = conversions.trajectory_to_msg(stop, NAMES)
    rest.header.stamp = heard.header.stamp
    client.trajectory_publisher.publish(rest)
    assert wait_for(lambda: arm.accepted_count == 2 or arm.rejected_count, 5.0)
    assert arm.rejected_count == 0 and arm.accepted_count == 2, arm.last_rejection
    assert wait_for(lambda: not arm.playing, 10.0)
    assert_allclose(arm.state.q, rest.points[-1].positions, atol=1e-12)
    # One stamped in the past that does not start where the arm was then is refused.
    wrong = command(arm.state.q + 0.2, arm.state.q + 0.4)
    wrong.header.stamp = client.get_clock().now().to_msg()
    client.trajectory_publisher.publish(wrong)
    assert wait_for(lambda: arm.rejected_count == 1, 5.0)
    assert 'start_tolerance' in arm.last_rejection


def test_a_pushed_arm_leaves_its_trajectory_until_a_new_one_comes(ros_graph: RosGraph) -> None:
    arm = ros_graph.fake_arm(time_scale=1.0, publish_rate=100.0)
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    send(client, command(Q0, np.array([1.2, 1.6])))
    arm.push(np.array([0.0, 0.1]))
    assert wait_for(lambda: not arm.playing, 10.0)
    assert_allclose(arm.state.q, [1.2, 1.7], atol=1e-12)  # the whole way displaced
    send(client, command(arm.state.q, np.array([1.0, 1.0])))
    assert arm.rejected_count == 0
    assert wait_for(lambda: not arm.playing, 10.0)
    assert_allclose(arm.state.q, [1.0, 1.0], atol=1e-12)


# --- any chain from its URDF -------------------------------------------------------------------

PANDA_JOINTS = [f'panda_joint{i}' for i in range(1, 8)]
#: The scenarios' Panda start (config/scenarios/arms/panda/*): inside every joint's limits.
PANDA_READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])


def panda_urdf() -> str:
    """Return the shipped Panda URDF (mesh names relative: the fake arm does not resolve them)."""
    return config_path('robots', 'panda', 'panda.urdf').read_text(encoding='utf-8')


def test_a_panda_urdf_gives_its_movable_joints_in_file_order_and_plays_them(
        ros_graph: RosGraph) -> None:
    urdf = panda_urdf()
    arm = ros_graph.fake_arm(robot_description=urdf, initial_positions=PANDA_READY.tolist(),
                             time_scale=10.0, publish_rate=100.0)
    assert arm._settings.joint_names == tuple(PANDA_JOINTS)  # the fingers are fixed joints
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    assert list(client.latest_state().name) == PANDA_JOINTS
    assert_allclose(positions(client), PANDA_READY)
    rng = np.random.default_rng(7)
    target = PANDA_READY + rng.uniform(-0.3, 0.3, 7)
    # Named in another order: the arm reorders the columns by name.
    order = rng.permutation(7)
    send(client, command(PANDA_READY[order], target[order],
                         names=[PANDA_JOINTS[i] for i in order]))
    assert arm.accepted_count == 1, arm.last_rejection
    assert wait_for(lambda: np.max(np.abs(positions(client) - target)) < 1e-9)
    final = client.next_states()[-1]
    assert list(final.name) == PANDA_JOINTS
    assert_allclose(final.velocity, np.zeros(7))
    # A joint the arm does not have: refused, logged, the arm stays.
    wrong = command(target, PANDA_READY, names=PANDA_JOINTS[:6] + ['panda_finger_joint1'])
    send(client, wrong)
    assert wait_for(lambda: arm.rejected_count == 1)
    assert "unknown joint(s) ['panda_finger_joint1']" in arm.last_rejection
    assert not arm.playing
    assert_allclose(arm.state.q, target, atol=1e-12)


def test_a_playing_chain_follows_the_quintic_of_joint_trajectory_controller(
        ros_graph: RosGraph) -> None:
    # Every published sample lies on the controller's interpolation of the trajectory: between
    # its points, the quintic through positions, velocities and accelerations.
    arm = ros_graph.fake_arm(robot_description=panda_urdf(), time_scale=2.0,
                             initial_positions=PANDA_READY.tolist(), publish_rate=100.0)
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    target = PANDA_READY + np.linspace(-0.4, 0.4, 7)
    msg = command(PANDA_READY, target, names=PANDA_JOINTS)
    send(client, msg)
    assert wait_for(lambda: not arm.playing, 20.0)
    trajectory = conversions.trajectory_from_msg(msg, PANDA_JOINTS)
    playback = Playback(trajectory, JointSample.at_rest(PANDA_READY))
    with client.lock:
        samples = [np.array(state.position) for _, state in client.joint_states]
    # The path's own parameter: each sample's time is found where joint 7 (monotonic on this
    # straight line) has its value; the other six joints must agree there.
    moving = [q for q in samples if 1e-6 < abs(q[6] - PANDA_READY[6]) < abs(target[6]
                                                                             - PANDA_READY[6])]
    assert len(moving) > 10
    times = np.linspace(0.0, trajectory.duration, 4001)
    curve = np.array([playback.sample(t)[0].q for t in times])
    for q in moving:
        i = int(np.argmin(np.abs(curve[:, 6] - q[6])))
        assert np.max(np.abs(curve[i] - q)) < 2e-3


def test_joint_names_set_with_a_urdf_are_exactly_the_simulated_joints(
        ros_graph: RosGraph) -> None:
    chosen = ['panda_joint4', 'panda_joint2']
    arm = ros_graph.fake_arm(robot_description=panda_urdf(), joint_names=chosen,
                             initial_positions=[-1.0, 0.2], time_scale=10.0)
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    assert list(client.latest_state().name) == chosen
    send(client, command(np.array([-1.0, 0.2]), np.array([-1.2, 0.4]), names=chosen))
    assert wait_for(lambda: np.max(np.abs(positions(client) - [-1.2, 0.4])) < 1e-9)
    assert arm.rejected_count == 0


def test_without_initial_positions_a_chain_starts_at_zero_or_its_nearest_limit(
        ros_graph: RosGraph) -> None:
    # The real Panda's joint 4 keeps within [-3.0718, -0.0698] rad: 0 is outside, so its upper
    # limit is taken.
    old = 'lower="-3.1416" upper="0.0873"'
    assert panda_urdf().count(old) == 1
    urdf = panda_urdf().replace(old, 'lower="-3.0718" upper="-0.0698"')
    arm = ros_graph.fake_arm(robot_description=urdf, initial_positions=[])
    expected = np.zeros(7)
    expected[3] = -0.0698
    assert_allclose(arm.state.q, expected)


def test_a_chain_urdf_that_cannot_be_read_stops_the_arm_at_start_up(
        ros_graph: RosGraph) -> None:
    broken = panda_urdf().replace('parent link="panda_link3"', 'parent link="nowhere"', 1)
    with pytest.raises(ConfigurationError) as refused:
        FakeArmNode(context=ros_graph.context, parameter_overrides=[
            Parameter('robot_description', value=broken),
            Parameter('initial_positions', value=PANDA_READY.tolist())])
    assert "unknown link 'nowhere'" in str(refused.value)
