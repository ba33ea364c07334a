"""The joint-space planner for chains, on the planar toy arm (a test double of the robot seam)."""

from __future__ import annotations

import numpy as np
import pytest
from support.toy_robots import PlanarArm
from trajga_ros.core.outcome import Outcome
from trajga_ros.planning.joint_space import JOINT_SPACE_CONFIG, JointSpaceProblem, plan
from trajga_ros.robot import Obstacles, PoseGoal

ARM = PlanarArm([1.0, 0.8, 0.5], link_radius=0.02)
CONFIG = JOINT_SPACE_CONFIG.with_overrides(max_planning_time=60.0, seed=3)


def wall() -> Obstacles:
    """Spheres across the outer sweep at 60 degrees: the stretched arm cannot pass."""
    r = np.array([1.6, 1.8, 2.0, 2.2])
    angle = np.radians(60.0)
    return Obstacles(sphere_centers=np.stack([r * np.cos(angle), r * np.sin(angle), 0 * r], 1),
                     sphere_radii=np.full(4, 0.08))


def independent_distance(q_path: np.ndarray, lengths: np.ndarray, radius: float,
                         centres: np.ndarray, radii: np.ndarray) -> float:
    """
    Least capsule-to-sphere and capsule-to-capsule distance over a joint path read linearly.

    Written apart from the toy arm's model: complex-number kinematics, the path densified so
    that no point of the arm moves more than 0.5 mm between two checked configurations.
    """
    reach = lengths.sum()
    pieces = []
    for a, b in zip(q_path[:-1], q_path[1:]):
        count = max(1, int(np.ceil(np.abs(b - a).sum() * reach / 5e-4)))
        pieces.append(a + np.linspace(0.0, 1.0, count, endpoint=False)[:, None] * (b - a))
    q = np.concatenate(pieces + [q_path[-1:]])
    joints = np.concatenate([np.zeros((len(q), 1)),
                             np.cumsum(lengths * np.exp(1j * np.cumsum(q, axis=1)), axis=1)], 1)
    best = np.inf
    for j in range(len(lengths)):
        p0, p1 = joints[:, j], joints[:, j + 1]
        for c, z, r in zip(centres[:, 0] + 1j * centres[:, 1], centres[:, 2], radii):
            d = np.sqrt(point_to_segment(c, p0, p1) ** 2 + z ** 2)
            best = min(best, float(np.min(d - r - radius)))
    for i in range(len(lengths)):
        for j in range(i + 2, len(lengths)):
            d = planar_segment_distance(joints[:, i], joints[:, i + 1], joints[:, j],
                                        joints[:, j + 1])
            best = min(best, float(np.min(d - 2 * radius)))
    return best


def point_to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from complex points ``p`` to segments ``a b``."""
    t = np.clip(((p - a) * np.conj(b - a)).real / np.maximum(np.abs(b - a) ** 2, 1e-300), 0, 1)
    return np.abs(p - (a + t * (b - a)))


def planar_segment_distance(a, b, c, d) -> np.ndarray:
    """Distance between complex segments ``a b`` and ``c d``: 0 when they cross."""
    def side(p, q, r):
        return ((q - p) * np.conj(r - p)).imag

    crossing = (side(a, b, c) * side(a, b, d) < 0) & (side(c, d, a) * side(c, d, b) < 0)
    ends = np.minimum.reduce([point_to_segment(a, c, d), point_to_segment(b, c, d),
                              point_to_segment(c, a, b), point_to_segment(d, a, b)])
    return np.where(crossing, 0.0, ends)


def check_reported(result, problem) -> None:
    """Check a success: certified by the robot, free under the independent check, T >= line."""
    assert result.outcome is Outcome.SUCCEEDED, result.reason
    q = result.joint_path
    assert np.allclose(q[0], problem.start) and np.allclose(q[-1], problem.goal)
    assert np.all(ARM.certify(q, problem.obstacles, problem.clearance))
    obstacles = problem.obstacles
    centres = np.concatenate([obstacles.points, obstacles.sphere_centers])
    radii = np.concatenate([np.zeros(len(obstacles.points)), obstacles.sphere_radii])
    distance = independent_distance(q, ARM.lengths, ARM.link_radius, centres, radii)
    assert distance >= problem.clearance - 5e-4
    straight = np.abs(problem.goal - problem.start) @ problem.weights
    assert result.cost >= straight - 1e-9
    assert result.cost == pytest.approx(problem.cost(q))
    assert result.ee_path.shape == (len(q), 3)
    assert np.allclose(result.ee_path, ARM.tip_position(q))
    trajectory = result.trajectory
    assert np.allclose(trajectory.q[-1], problem.goal)
    assert np.all(np.abs(trajectory.qd) <= problem.max_velocity * 1.001 + 1e-9)


def test_a_free_straight_line_is_reported():
    obstacles = Obstacles(points=np.array([[-2.0, -0.5, 0.0]]))
    problem = JointSpaceProblem(ARM, obstacles, [0.0, 0.3, 0.2], [1.0, -0.4, 0.6],
                                clearance=0.01)
    result = plan(problem, CONFIG)
    check_reported(result, problem)
    assert result.path_source == 'straight_joint_motion'
    assert result.cost == pytest.approx(np.abs(problem.goal - problem.start).sum())


def test_a_wall_forces_a_certified_detour():
    problem = JointSpaceProblem(ARM, wall(), [0.0, 0.0, 0.0], [2.0, 0.0, 0.0], clearance=0.01)
    assert not np.all(ARM.certify(np.linspace(problem.start, problem.goal, 50), wall(), 0.01))
    result = plan(problem, CONFIG)
    check_reported(result, problem)
    assert result.path_source != 'straight_joint_motion'
    assert result.cost > 2.0


def test_equal_seeds_give_equal_plans():
    problem = JointSpaceProblem(ARM, wall(), [0.0, 0.0, 0.0], [2.0, 0.0, 0.0], clearance=0.01)
    first, second = plan(problem, CONFIG), plan(problem, CONFIG)
    assert first.path_source == second.path_source
    assert np.array_equal(first.joint_path, second.joint_path)


def test_weights_change_what_counts():
    problem = JointSpaceProblem(ARM, wall(), [0.0, 0.0, 0.0], [2.0, 0.0, 0.0], clearance=0.01,
                                weights=[1.0, 0.2, 0.2])
    result = plan(problem, CONFIG)
    check_reported(result, problem)
    motion = np.abs(np.diff(result.joint_path, axis=0)).sum(axis=0)
    assert result.cost == pytest.approx(motion @ [1.0, 0.2, 0.2])


def test_a_pose_goal_plans_to_an_inverse_kinematics_configuration():
    target = ARM.tip_position(np.array([1.5, 0.5, -0.4]))
    problem = JointSpaceProblem(ARM, Obstacles(points=np.array([[0.0, -1.5, 0.0]])),
                                [0.0, 0.0, 0.0], PoseGoal(target, tolerance=1e-4), clearance=0.01)
    result = plan(problem, CONFIG)
    assert result.outcome is Outcome.SUCCEEDED, result.reason
    assert np.linalg.norm(result.ee_path[-1, :2] - target[:2]) <= 1e-4
    assert np.all(ARM.certify(result.joint_path, problem.obstacles, 0.01))


def test_start_outside_the_limits_is_unreachable():
    arm = PlanarArm([1.0, 1.0], limits=[[-1.0, 1.0], [-2.0, 2.0]])
    result = plan(JointSpaceProblem(arm, Obstacles(), [1.5, 0.0], [0.0, 0.0]), CONFIG)
    assert result.outcome is Outcome.START_UNREACHABLE
    assert 'joint1' in result.reason


def test_ends_in_collision_name_the_pair():
    obstacles = Obstacles(points=np.array([[1.5, 0.0, 0.0]]))
    result = plan(JointSpaceProblem(ARM, obstacles, [0.0, 0.0, 0.0], [2.0, 0.0, 0.0]), CONFIG)
    assert result.outcome is Outcome.START_IN_COLLISION
    assert 'link2 - obstacle' in result.reason
    result = plan(JointSpaceProblem(ARM, obstacles, [2.0, 0.0, 0.0], [0.0, 0.0, 0.0]), CONFIG)
    assert result.outcome is Outcome.GOAL_IN_COLLISION
    assert 'link2' in result.reason


def test_an_unreachable_pose_says_how_close_inverse_kinematics_came():
    problem = JointSpaceProblem(ARM, Obstacles(), [0.0, 0.0, 0.0],
                                PoseGoal(np.array([3.0, 0.0, 0.0])))
    result = plan(problem, CONFIG)
    assert result.outcome is Outcome.GOAL_UNREACHABLE
    assert '700.0 mm' in result.reason


def test_obstacles_the_robot_cannot_check_are_invalid_input():
    boxes = Obstacles(box_centers=np.array([[5.0, 5.0, 0.0]]), box_half_sizes=np.ones((1, 3)),
                      box_rotations=np.eye(3)[None])
    result = plan(JointSpaceProblem(ARM, boxes, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]), CONFIG)
    assert result.outcome is Outcome.INVALID_INPUT


def test_the_same_start_and_goal_is_trivial():
    result = plan(JointSpaceProblem(ARM, Obstacles(), [0.1, 0.2, 0.3], [0.1, 0.2, 0.3]), CONFIG)
    assert result.outcome is Outcome.SUCCEEDED and result.path_source == 'trivial'
    assert result.cost == 0.0


def enclosed() -> JointSpaceProblem:
    """Build a goal the one-link arm reaches only through a point either way round: no path."""
    arm = PlanarArm([1.0], link_radius=0.01)
    points = np.array([[0.0, 0.5, 0.0], [0.0, -0.5, 0.0]])
    return JointSpaceProblem(arm, Obstacles(points=points), [0.0], [3.0], clearance=0.0)


def test_the_time_budget_ends_a_hopeless_search():
    problem = enclosed()
    result = plan(problem, CONFIG.with_overrides(max_planning_time=0.2))
    assert result.outcome in (Outcome.TIMED_OUT, Outcome.NO_VALID_PATH)
    assert len(result.joint_path) == 0


def test_should_stop_preempts():
    calls = []

    def stop() -> bool:
        calls.append(1)
        return len(calls) > 3

    result = plan(enclosed(), CONFIG, should_stop=stop)
    assert result.outcome is Outcome.PREEMPTED


@pytest.mark.parametrize('field, value', [
    ('clearance', -1.0), ('weights', [0.0, 0.0, 0.0]), ('weights', [1.0, -1.0, 1.0]),
    ('interior_points', 0), ('steps', 2), ('dense_factor', 0), ('max_velocity', 0.0),
    ('start', [0.0, np.nan, 0.0]), ('goal', [0.0, 0.0]), ('interior_points', 2.5)])
def test_bad_fields_raise_naming_them(field, value):
    arguments = {'robot': ARM, 'obstacles': Obstacles(), 'start': [0.0, 0.0, 0.0],
                 'goal': [1.0, 0.0, 0.0], field: value}
    with pytest.raises(ValueError, match=field):
        JointSpaceProblem(**arguments)
