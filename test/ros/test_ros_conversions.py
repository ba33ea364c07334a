"""Tests of ros.messages.conversions: messages to arrays and back, without a ROS graph."""

from __future__ import annotations

import math
from typing import Callable

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Pose
import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from trajga_ros.core.timing import time_parameterise, Trajectory
from trajga_ros.ros.messages import conversions

NAMES = ['joint1', 'joint2']


@pytest.mark.parametrize('seconds', [0.0, 1e-9, 0.5, 1.5, 3.999999999, 1234.25])
def test_duration_round_trip(seconds: float) -> None:
    duration = conversions.duration_from_seconds(seconds)
    assert 0 <= duration.nanosec < 1_000_000_000
    assert conversions.seconds_from_duration(duration) == pytest.approx(seconds, abs=1e-9)


def test_duration_refuses_nan() -> None:
    with pytest.raises(ValueError, match='finite'):
        conversions.duration_from_seconds(math.nan)


def test_time_nanoseconds_round_trip() -> None:
    stamp = conversions.time_from_nanoseconds(12_345_678_901)
    assert (stamp.sec, stamp.nanosec) == (12, 345_678_901)
    assert conversions.nanoseconds_from_time(stamp) == 12_345_678_901


def test_pose_gives_xy_and_ignores_z_and_orientation() -> None:
    pose = conversions.xy_to_pose([0.3, -0.4], yaw=1.0)
    pose.position.z = 5.0
    assert_array_equal(conversions.pose_to_xy(pose), [0.3, -0.4])
    assert pose.orientation.z == pytest.approx(math.sin(0.5))
    assert pose.orientation.w == pytest.approx(math.cos(0.5))


@pytest.mark.parametrize('field', ['position.x', 'position.y', 'position.z', 'orientation.x',
                                   'orientation.w'])
@pytest.mark.parametrize('value', [math.nan, math.inf, -math.inf])
def test_pose_with_a_non_finite_field_is_refused(field: str, value: float) -> None:
    pose = Pose()
    part, name = field.split('.')
    setattr(getattr(pose, part), name, value)
    with pytest.raises(ValueError, match='goal has a non-finite value'):
        conversions.pose_to_xy(pose, 'goal')


def test_pose_stamped_has_frame_and_stamp() -> None:
    stamp = conversions.time_from_nanoseconds(7)
    msg = conversions.pose_stamped([1.0, 2.0], 'base_link', stamp)
    assert msg.header.frame_id == 'base_link'
    assert msg.header.stamp == stamp
    assert_array_equal(conversions.pose_to_xy(msg.pose), [1.0, 2.0])


def test_obstacles_round_trip() -> None:
    points = np.array([[-0.2, 1.5], [0.3, 0.4]])
    msg = conversions.points_to_pose_array(points, 'base_link')
    assert msg.header.frame_id == 'base_link'
    assert_array_equal(conversions.pose_array_to_points(msg), points)
    empty = conversions.points_to_pose_array(np.zeros((0, 2)), 'base_link')
    assert conversions.pose_array_to_points(empty).shape == (0, 2)


def test_obstacle_with_nan_is_refused_by_index() -> None:
    msg = conversions.points_to_pose_array([[0.0, 1.0], [math.nan, 1.0]], 'base_link')
    with pytest.raises(ValueError, match='obstacle 1'):
        conversions.pose_array_to_points(msg)


def test_path_round_trip_with_end_effector_heading() -> None:
    ee_path = np.array([[1.7, 0.8], [0.0, 1.9], [-1.8, 0.2]])
    yaw = np.array([0.1, 1.6, 3.0])
    msg = conversions.ee_path_to_path(ee_path, 'base_link', yaw=yaw)
    assert msg.header.frame_id == 'base_link'
    assert all(pose.header.frame_id == 'base_link' for pose in msg.poses)
    assert_array_equal(conversions.path_to_points(msg), ee_path)
    headings = [2.0 * math.atan2(pose.pose.orientation.z, pose.pose.orientation.w)
                for pose in msg.poses]
    assert_allclose(headings, yaw)
    assert conversions.path_to_points(conversions.ee_path_to_path(np.zeros((0, 2)), 'b')
                                      ).shape == (0, 2)


def _joint_state(names: list[str], position: list[float],
                 velocity: list[float] | None = None) -> JointState:
    msg = JointState(name=names, position=position)
    if velocity is not None:
        msg.velocity = velocity
    return msg


def test_joint_state_is_read_in_our_order_ignoring_other_joints() -> None:
    msg = _joint_state(['gripper', 'joint2', 'joint1'], [9.0, 0.2, 0.1], [0.0, -1.0, 1.0])
    q, qd = conversions.joint_state_positions(msg, NAMES)
    assert_array_equal(q, [0.1, 0.2])
    assert_array_equal(qd, [1.0, -1.0])
    q, qd = conversions.joint_state_positions(_joint_state(NAMES, [0.1, 0.2]), NAMES)
    assert qd is None


@pytest.mark.parametrize('msg, match', [
    (_joint_state(['joint1'], [0.1]), 'lacks'),
    (_joint_state(['joint1', 'joint1', 'joint2'], [0.1, 0.1, 0.2]), 'more than once'),
    (_joint_state(NAMES, [0.1]), 'positions'),
    (_joint_state(NAMES, [0.1, 0.2], [1.0]), 'velocities'),
    (_joint_state(NAMES, [0.1, math.nan]), 'non-finite'),
], ids=['missing', 'duplicate', 'short_positions', 'short_velocities', 'nan'])
def test_bad_joint_state_is_refused(msg: JointState, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        conversions.joint_state_positions(msg, NAMES)


def test_joint_state_message() -> None:
    stamp = conversions.time_from_nanoseconds(5)
    msg = conversions.joint_state(NAMES, np.array([0.1, 0.2]), np.array([0.0, 1.0]), stamp)
    assert list(msg.name) == NAMES
    assert_array_equal(msg.position, [0.1, 0.2])
    assert_array_equal(msg.velocity, [0.0, 1.0])
    assert msg.header.stamp == stamp


@pytest.fixture(scope='module')
def trajectory() -> Trajectory:
    q = np.stack([np.linspace(0.1, 2.5, 30), 0.7 + 0.3 * np.sin(np.linspace(0, 3, 30))], axis=1)
    return time_parameterise(q, [1.0, 1.0], [2.0, 2.0])


def test_trajectory_message_is_one_a_controller_accepts(trajectory: Trajectory) -> None:
    msg = conversions.trajectory_to_msg(trajectory, NAMES, 'base_link')
    assert list(msg.joint_names) == NAMES
    assert msg.header.frame_id == 'base_link'
    assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (0, 0)
    assert len(msg.points) == len(trajectory.t)
    times = [conversions.seconds_from_duration(p.time_from_start) for p in msg.points]
    assert times[0] == 0.0
    assert np.all(np.diff(times) > 0)
    for point in msg.points:
        assert len(point.positions) == len(point.velocities) == len(point.accelerations) == 2
        assert len(point.effort) == 0
    assert_array_equal(msg.points[0].positions, trajectory.q[0])
    assert_array_equal(msg.points[-1].positions, trajectory.q[-1])
    assert_array_equal(msg.points[-1].velocities, [0.0, 0.0])


def test_trajectory_round_trip(trajectory: Trajectory) -> None:
    msg = conversions.trajectory_to_msg(trajectory, NAMES)
    arrays = conversions.trajectory_from_msg(msg, NAMES)
    assert_allclose(arrays.t, trajectory.t, atol=1e-9)
    assert_array_equal(arrays.q, trajectory.q)
    assert_array_equal(arrays.qd, trajectory.qd)
    assert_array_equal(arrays.qdd, trajectory.qdd)


def test_trajectory_times_stay_strictly_increasing_after_rounding() -> None:
    zeros = np.zeros((3, 2))
    trajectory = Trajectory(np.array([0.0, 1e-10, 1.0]), np.array([[0, 0], [0, 0], [1, 1.0]]),
                            zeros, zeros)
    msg = conversions.trajectory_to_msg(trajectory, NAMES)
    nanoseconds = [p.time_from_start.sec * 10**9 + p.time_from_start.nanosec
                   for p in msg.points]
    assert nanoseconds == [0, 1, 10**9]


def test_trajectory_with_wrong_joint_count_is_not_built(trajectory: Trajectory) -> None:
    with pytest.raises(ValueError, match='joint names'):
        conversions.trajectory_to_msg(trajectory, ['joint1'])


def _command(names: list[str] | None = None, times: list[float] | None = None,
             edit: Callable[[list[JointTrajectoryPoint]], None] | None = None
             ) -> JointTrajectory:
    """Build a valid 3-point command, then let ``edit`` break its points."""
    times = [0.0, 0.5, 1.0] if times is None else times
    msg = JointTrajectory(joint_names=NAMES if names is None else names)
    for i, t in enumerate(times):
        point = JointTrajectoryPoint(positions=[0.1 * i, 0.2 * i], velocities=[0.0, 0.0],
                                     accelerations=[0.0, 0.0])
        point.time_from_start = conversions.duration_from_seconds(t)
        msg.points.append(point)
    if edit is not None:
        edit(msg.points)
    return msg


def _set(i: int, field: str, value: list[float]) -> Callable[[list[JointTrajectoryPoint]], None]:
    def edit(points: list[JointTrajectoryPoint]) -> None:
        setattr(points[i], field, value)
    return edit


def _no_velocities(points: list[JointTrajectoryPoint]) -> None:
    for point in points:
        point.velocities = []


@pytest.mark.parametrize('msg, match', [
    (_command(names=[]), 'no joint_names'),
    (_command(names=['joint1', 'elbow']), 'unknown joint'),
    (_command(names=['joint1', 'joint1']), 'more than once'),
    (_command(edit=_set(1, 'positions', [0.1])), '1 positions for 2 joints'),
    (_command(edit=_set(2, 'velocities', [0.0, 0.0, 0.0])), '3 velocities'),
    (_command(edit=_set(0, 'effort', [1.0])), 'effort'),
    (_command(edit=_set(1, 'velocities', [])), 'some points but not for others'),
    (_command(edit=_no_velocities), 'without velocities'),
    (_command(edit=_set(1, 'positions', [math.nan, 0.0])), 'non-finite positions'),
    (_command(edit=_set(2, 'accelerations', [math.inf, 0.0])), 'non-finite accelerations'),
    (_command(times=[0.0, 0.5, 0.5]), 'not strictly increasing'),
    (_command(times=[0.0, 0.7, 0.5]), 'not strictly increasing'),
], ids=['no_names', 'unknown_joint', 'duplicate_joint', 'short_positions', 'long_velocities',
        'effort_size', 'mixed_velocities', 'accelerations_only', 'nan_position',
        'inf_acceleration', 'equal_times', 'decreasing_times'])
def test_malformed_trajectory_is_refused_with_a_reason(msg: JointTrajectory, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        conversions.trajectory_from_msg(msg, NAMES)


def test_negative_first_time_is_refused() -> None:
    msg = _command()
    msg.points[0].time_from_start = Duration(sec=-1, nanosec=0)
    with pytest.raises(ValueError, match='negative'):
        conversions.trajectory_from_msg(msg, NAMES)


def test_trajectory_with_permuted_joints_is_reordered() -> None:
    msg = _command(names=['joint2', 'joint1'])
    arrays = conversions.trajectory_from_msg(msg, NAMES)
    assert_array_equal(arrays.q, [[0.0, 0.0], [0.2, 0.1], [0.4, 0.2]])


def test_trajectory_without_points_is_valid() -> None:
    arrays = conversions.trajectory_from_msg(JointTrajectory(joint_names=NAMES), NAMES)
    assert len(arrays) == 0
    assert arrays.duration == 0.0


def test_trajectory_with_positions_only_has_no_derivatives() -> None:
    def strip(points: list[JointTrajectoryPoint]) -> None:
        for point in points:
            point.velocities, point.accelerations = [], []
    arrays = conversions.trajectory_from_msg(_command(edit=strip), NAMES)
    assert arrays.qd is None and arrays.qdd is None
    assert arrays.duration == 1.0


# --- joint signs (a URDF joint about -z turns the other way) ---------------------------------

def test_joint_signs_turn_joint_states_into_the_planners_angles() -> None:
    msg = conversions.joint_state(NAMES, [0.4, -0.7], [0.1, -0.2])
    q, qd = conversions.joint_state_positions(msg, NAMES, (1, -1))
    assert_array_equal(q, [0.4, 0.7])
    assert_array_equal(qd, [0.1, 0.2])
    q, qd = conversions.joint_state_positions(conversions.joint_state(NAMES, [0.4, -0.7]),
                                              NAMES, (-1, -1))
    assert_array_equal(q, [-0.4, 0.7]) and qd is None


def test_joint_signs_turn_a_trajectory_into_the_arms_convention(trajectory: Trajectory) -> None:
    msg = conversions.trajectory_to_msg(trajectory, NAMES, 'base_link', (1, -1))
    arrays = conversions.trajectory_from_msg(msg, NAMES)
    assert_array_equal(arrays.q, trajectory.q * [1, -1])
    assert_array_equal(arrays.qd, trajectory.qd * [1, -1])
    assert_array_equal(arrays.qdd, trajectory.qdd * [1, -1])
    signed = conversions.signed_trajectory(trajectory, (1, -1))
    assert_array_equal(signed.t, trajectory.t)
    unsigned = conversions.trajectory_from_msg(conversions.trajectory_to_msg(signed, NAMES),
                                               NAMES)
    assert_array_equal(unsigned.q, arrays.q)
    # Read back through the same signs, the arm's state is the planner's trajectory again.
    state = conversions.joint_state(NAMES, arrays.q[-1], arrays.qd[-1])
    q, qd = conversions.joint_state_positions(state, NAMES, (1, -1))
    assert_array_equal(q, trajectory.q[-1]) and np.all(qd == trajectory.qd[-1])
