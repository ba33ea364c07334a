"""Tests of trajga_ros.ros.planner.markers: the RViz picture of a plan, without a ROS graph."""

from __future__ import annotations

from collections import Counter
import dataclasses

import numpy as np
from numpy.testing import assert_allclose
import pytest
from support.ros_results import fake_result
from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import PRESETS
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario
from trajga_ros.io.serialize import summary_line
from trajga_ros.planning import plan, PlanningProblem, PlanResult
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.ros.planner import markers
from visualization_msgs.msg import Marker, MarkerArray

FRAME = 'arm_base'
#: The paper's one-obstacle case (k = 2), with a clearance of 5 cm.
PROBLEM = dataclasses.replace(
    load_scenario(config_path('scenarios', 'paper_one_obstacle_neg.yaml')).problem,
    scene=Scene(np.array([[-0.2, 1.5]]), 0.05))
FAILED = fake_result(Outcome.NO_VALID_PATH, 'no collision-free path found in 5 generations '
                    '(240 paths evaluated)', generations=5)


@pytest.fixture(scope='module')
def success() -> PlanResult:
    result = plan(PROBLEM, PRESETS['default'].with_overrides(seed=1))
    assert result.outcome is Outcome.SUCCEEDED
    return result


def by_namespace(msg: MarkerArray) -> dict[str, list[Marker]]:
    grouped: dict[str, list[Marker]] = {}
    for marker in msg.markers[1:]:
        grouped.setdefault(marker.ns, []).append(marker)
    return grouped


def xy(points: list) -> np.ndarray:
    return np.array([[p.x, p.y] for p in points])


def check_common(msg: MarkerArray) -> None:
    """Check what every plan's markers share: DELETEALL first, the frame, z = 0, unique ids."""
    first = msg.markers[0]
    assert first.action == Marker.DELETEALL and first.ns == ''  # every namespace
    assert Counter(m.action for m in msg.markers) == {Marker.DELETEALL: 1,
                                                      Marker.ADD: len(msg.markers) - 1}
    keys = [(m.ns, m.id) for m in msg.markers[1:]]
    assert len(keys) == len(set(keys))
    for marker in msg.markers:
        assert marker.header.frame_id == FRAME
        assert (marker.header.stamp.sec, marker.header.stamp.nanosec) == (0, 0)
    for marker in msg.markers[1:]:
        assert marker.ns in markers.NAMESPACES
        assert marker.frame_locked and marker.lifetime.sec == marker.lifetime.nanosec == 0
        assert marker.pose.position.z == 0.0 and all(p.z == 0.0 for p in marker.points)
        assert marker.pose.orientation.w == 1.0  # RViz refuses an all-zero quaternion
        assert 0.0 < marker.color.a <= 1.0
        if marker.type == Marker.LINE_STRIP:
            assert len(marker.points) >= 2 and marker.scale.x > 0.0
        elif marker.type == Marker.SPHERE:
            assert marker.scale.x == marker.scale.y == marker.scale.z > 0.0


def test_a_success_shows_the_scene_the_path_and_the_arm(success: PlanResult) -> None:
    msg = markers.plan_markers(PROBLEM, success, FRAME, 'request 3')
    check_common(msg)
    groups = by_namespace(msg)
    assert {ns: len(items) for ns, items in groups.items()} == {
        'obstacles': 1, 'reach': 1, 'endpoints': 2, 'interior_points': 2, 'path': 1,
        'arm_start': 1, 'arm_target': 1, 'status': 1}
    [obstacle] = groups['obstacles']
    assert obstacle.type == Marker.SPHERE and obstacle.scale.x == pytest.approx(0.1)
    assert_allclose([obstacle.pose.position.x, obstacle.pose.position.y], [-0.2, 1.5])
    start, target = groups['endpoints']
    assert_allclose([start.pose.position.x, start.pose.position.y], PROBLEM.start)
    assert_allclose([target.pose.position.x, target.pose.position.y], PROBLEM.target)
    assert_allclose([[m.pose.position.x, m.pose.position.y] for m in groups['interior_points']],
                    success.interior_points)
    [path] = groups['path']
    assert path.type == Marker.LINE_STRIP
    assert_allclose(xy(path.points), success.ee_path)
    for ns, q in (('arm_start', success.joint_path[0]), ('arm_target', success.joint_path[-1])):
        [arm] = groups[ns]
        assert arm.type == Marker.LINE_STRIP and len(arm.points) == 3  # base, elbow, tip
        assert_allclose(xy(arm.points), PROBLEM.arm.joint_positions(q), atol=1e-12)
    assert_allclose(xy(groups['arm_start'][0].points)[-1], PROBLEM.start, atol=1e-9)
    assert_allclose(xy(groups['arm_target'][0].points)[-1], PROBLEM.target, atol=1e-9)
    [status] = groups['status']
    assert status.type == Marker.TEXT_VIEW_FACING
    assert status.text.startswith('request 3\nSUCCEEDED: cost ')
    assert status.text.replace('\n', ' ') == f'request 3 {summary_line(success)}'
    assert f'{success.cost_deg:.2f} deg' in status.text
    assert status.pose.position.y > PROBLEM.arm.outer_radius


def test_a_failure_shows_the_scene_and_the_reason_without_a_path() -> None:
    msg = markers.plan_markers(PROBLEM, FAILED, FRAME)
    check_common(msg)
    groups = by_namespace(msg)
    assert {ns: len(items) for ns, items in groups.items()} == {
        'obstacles': 1, 'reach': 1, 'endpoints': 2, 'arm_start': 1, 'arm_target': 1,
        'status': 1}
    arm = PROBLEM.arm
    assert_allclose(xy(groups['arm_start'][0].points),
                    arm.joint_positions(arm.inverse(PROBLEM.start)), atol=1e-12)
    assert_allclose(xy(groups['arm_target'][0].points),
                    arm.joint_positions(arm.inverse(PROBLEM.target)), atol=1e-12)
    [status] = groups['status']
    assert status.text.replace('\n', ' ') == f'NO_VALID_PATH: {FAILED.reason}'
    assert all(len(line) <= markers.TEXT_COLUMNS for line in status.text.split('\n'))
    assert status.color.r > status.color.g  # red, not the white of a success


@pytest.mark.parametrize('clearance, diameter', [
    (0.0, markers.MIN_OBSTACLE_DIAMETER), (0.005, markers.MIN_OBSTACLE_DIAMETER),
    (0.02, 0.04), (0.3, 0.6)])
def test_an_obstacle_sphere_is_twice_the_clearance_and_never_invisible(
        clearance: float, diameter: float) -> None:
    problem = dataclasses.replace(PROBLEM, scene=Scene(np.array([[-0.2, 1.5], [1.0, 1.5]]),
                                                       clearance))
    spheres = by_namespace(markers.plan_markers(problem, FAILED, FRAME))['obstacles']
    assert [m.id for m in spheres] == [0, 1]
    for sphere in spheres:
        assert sphere.scale.x == sphere.scale.y == sphere.scale.z == pytest.approx(diameter)


def test_no_obstacles_means_no_obstacle_markers() -> None:
    problem = dataclasses.replace(PROBLEM, scene=Scene(np.zeros((0, 2)), 0.02))
    assert 'obstacles' not in by_namespace(markers.plan_markers(problem, FAILED, FRAME))


def test_both_reach_circles_are_drawn_when_the_links_differ() -> None:
    arm = TwoLinkArm(np.array([1.0, 0.6]))
    problem = PlanningProblem(arm=arm, scene=Scene(np.zeros((0, 2))),
                              start=np.array([1.2, 0.5]), target=np.array([-1.0, 0.6]))
    outer, inner = by_namespace(markers.plan_markers(problem, FAILED, FRAME))['reach']
    assert_allclose(np.hypot(*xy(outer.points).T), 1.6)
    assert_allclose(np.hypot(*xy(inner.points).T), 0.4)
    assert_allclose(xy(outer.points)[0], xy(outer.points)[-1])  # closed


def test_an_end_out_of_reach_draws_no_arm_there() -> None:
    problem = dataclasses.replace(PROBLEM, target=np.array([3.0, 0.0]))
    result = PlanResult(Outcome.GOAL_UNREACHABLE, 'target (3.000, 0.000) is out of reach')
    groups = by_namespace(markers.plan_markers(problem, result, FRAME))
    assert 'arm_target' not in groups and len(groups['arm_start']) == 1
    assert groups['status'][0].text.startswith('GOAL_UNREACHABLE: target')
