"""
The planar two-link arm behind the robot seam (trajga_ros.robot.two_link.robot).

Held against the functions it adapts: TwoLinkArm's kinematics, link_distances and the exact
continuous check interval_safety_axis_first (numpy reference and compiled, which must agree).
"""

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest
from support.kernels import COMPILED
from trajga_ros.robot import Obstacles, PoseGoal, Robot
from trajga_ros.robot.two_link import certify
from trajga_ros.robot.two_link.collision import interval_safety_axis_first, link_distances, Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.robot.two_link.robot import CERTIFY_SUBDIVISIONS, TwoLinkRobot

ANGLES = st.floats(-4.0, 4.0, allow_nan=False)


def _points(xy):
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    return Obstacles(points=np.column_stack([xy, np.full(len(xy), 7.0)]))


def test_it_is_a_robot_with_the_arms_names_and_limits():
    arm = TwoLinkArm([0.8, 0.6], [[-np.pi, np.pi], [0.0, 2.5]])
    robot = TwoLinkRobot(arm, ('shoulder', 'elbow'), max_velocity=[1.5, 2.0])
    assert isinstance(robot, Robot)
    assert robot.dof == 2 and robot.joint_names == ('shoulder', 'elbow')
    assert robot.name == 'two_link'
    assert_array_equal(robot.joint_limits, arm.joint_limits)
    assert_array_equal(robot.max_velocity, [1.5, 2.0])
    assert_array_equal(TwoLinkRobot().max_velocity, [1.0, 1.0])
    # The limits returned are copies: the arm's own cannot be changed through them.
    robot.joint_limits[0, 0] = 5.0
    assert robot.joint_limits[0, 0] == -np.pi


@pytest.mark.parametrize('names, velocity', [(('a',), 1.0), (('a', 'a'), 1.0),
                                              (('a', 'b'), 0.0), (('a', 'b'), [1.0, np.nan])])
def test_bad_names_or_velocities_are_refused(names, velocity):
    with pytest.raises(ValueError):
        TwoLinkRobot(joint_names=names, max_velocity=velocity)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(ANGLES, ANGLES), min_size=1, max_size=6))
def test_tip_position_is_the_forward_kinematics_in_the_plane(angles):
    robot = TwoLinkRobot(TwoLinkArm([1.2, 0.7]))
    q = np.array(angles)
    tip = robot.tip_position(q)
    assert tip.shape == (len(q), 3)
    assert_allclose(tip[:, :2], robot.arm.forward(q))
    assert_array_equal(tip[:, 2], 0.0)
    assert_array_equal(robot.within_limits(q), robot.arm.within_limits(q))


@settings(max_examples=80, deadline=None)
@given(ANGLES, st.floats(0.05, 3.05), st.sampled_from(['down', 'up']))
def test_inverse_returns_every_turn_inside_the_limits(theta1, theta2, elbow):
    # Joint 1 spans more than a turn: a pose has one or two representatives.
    arm = TwoLinkArm([1.0, 0.8], [[-5.0, 5.0], [-3.1, 3.1]], elbow)
    robot = TwoLinkRobot(arm)
    q = np.array([theta1, theta2 if elbow == 'down' else -theta2])
    goal = PoseGoal(position=np.append(arm.forward(q), 0.3))
    found = robot.inverse(goal)
    assert found.position_error == 0.0
    assert_allclose(found.configurations, arm.representatives(arm.inverse(arm.forward(q))))
    assert len(found.configurations) >= 1
    assert np.all(robot.within_limits(found.configurations))
    assert_allclose(robot.tip_position(found.configurations)[:, :2],
                    np.broadcast_to(goal.position[:2], (len(found.configurations), 2)),
                    atol=1e-9)
    # The configuration the pose came from is one of them, up to whole turns of joint 1.
    d = found.configurations - q
    turns = np.abs((d[:, 0] + np.pi) % (2 * np.pi) - np.pi)
    assert np.any((turns < 1e-7) & (np.abs(d[:, 1]) < 1e-7))
    # Every turn inside the limits: one more either way would leave them.
    assert np.all(found.configurations[0, 0] - 2 * np.pi < -5.0)
    assert np.all(found.configurations[-1, 0] + 2 * np.pi > 5.0)


def test_inverse_out_of_reach_says_how_far():
    robot = TwoLinkRobot(TwoLinkArm([1.0, 0.5]))
    far = robot.inverse(PoseGoal(position=np.array([0.0, 2.0, 0.0])))
    assert far.configurations.shape == (0, 2) and far.position_error == pytest.approx(0.5)
    near = robot.inverse(PoseGoal(position=np.array([0.1, 0.1, 0.0])))
    assert near.configurations.shape == (0, 2)
    assert near.position_error == pytest.approx(0.5 - np.hypot(0.1, 0.1))
    # Reachable, but the limits ([0, pi] for both) exclude it on the down branch.
    below = robot.inverse(PoseGoal(position=np.array([0.0, -1.2, 0.0])))
    assert below.configurations.shape == (0, 2) and below.position_error == 0.0


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(ANGLES, ANGLES), min_size=1, max_size=5),
       st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2)), min_size=1, max_size=4))
def test_clearance_is_the_least_link_distance(angles, obstacles):
    robot = TwoLinkRobot(TwoLinkArm([1.0, 0.9]))
    q = np.array(angles)
    expected = link_distances(q, robot.arm.link_lengths, np.array(obstacles)).min(axis=(-2, -1))
    assert_allclose(robot.clearance(q, _points(obstacles)), expected)


def test_no_obstacles_is_infinite_clearance_and_other_kinds_are_refused():
    robot = TwoLinkRobot()
    assert_array_equal(robot.clearance(np.zeros((3, 2)), Obstacles()), np.inf)
    spheres = Obstacles(sphere_centers=np.zeros((1, 3)), sphere_radii=np.ones(1))
    with pytest.raises(ValueError, match='sphere_centers'):
        robot.clearance(np.zeros(2), spheres)
    with pytest.raises(ValueError, match='box_centers'):
        robot.certify(np.zeros((2, 2)), Obstacles(box_centers=np.zeros((1, 3)),
                                                  box_half_sizes=np.ones((1, 3)),
                                                  box_rotations=np.eye(3)[None]), 0.0)
    with pytest.raises(ValueError, match='shape'):
        robot.certify(np.zeros((4, 3)), Obstacles(), 0.0)


def _random_paths(seed):
    rng = np.random.default_rng(seed)
    robot = TwoLinkRobot(TwoLinkArm(rng.uniform(0.5, 1.5, 2)))
    obstacles = rng.uniform(-2.0, 2.0, (int(rng.integers(1, 6)), 2))
    q_path = rng.uniform(-3.0, 3.0, (3, 4, 7, 2))
    return robot, obstacles, q_path, float(rng.choice([0.0, 0.05, 0.2]))


@pytest.mark.parametrize('seed', range(8))
def test_certify_is_the_exact_segment_test(seed):
    robot, obstacles, q_path, clearance = _random_paths(seed)
    safe = robot.certify(q_path, _points(obstacles), clearance)
    expected = interval_safety_axis_first(np.moveaxis(q_path, -1, 0), robot.arm.link_lengths,
                                          Scene(obstacles, clearance),
                                          subdivisions=CERTIFY_SUBDIVISIONS)
    assert safe.shape == (3, 4, 6)
    assert_array_equal(safe, expected)
    # Never optimistic: a certified segment keeps the clearance at every sample along it.
    fine = q_path[..., :-1, None, :] + np.linspace(0, 1, 9)[:, None] \
        * np.diff(q_path, axis=-2)[..., None, :]
    distance = robot.clearance(fine, _points(obstacles))
    assert np.all(distance[safe] >= clearance - 1e-9)


@COMPILED
@pytest.mark.parametrize('seed', range(8))
def test_the_compiled_certificate_is_the_reference(seed):
    robot, obstacles, q_path, clearance = _random_paths(seed)
    axis_first = np.moveaxis(q_path, -1, 0)
    scene = Scene(obstacles, clearance)
    for depth, second_look in ((0, False), (0, True), (3, True)):
        assert_array_equal(
            certify.interval_safety_axis_first(axis_first, robot.arm.link_lengths, scene, 0.01,
                                               depth, second_look, compiled=True),
            certify.interval_safety_axis_first(axis_first, robot.arm.link_lengths, scene, 0.01,
                                               depth, second_look, compiled=False))
