"""Tests of trajga_ros.ros.planner.chain_markers: a chain plan's RViz picture, without a graph."""

from __future__ import annotations

from collections import Counter

import numpy as np
from numpy.testing import assert_allclose
import pytest
from support.ros_results import fake_result
from trajga_ros.core.outcome import Outcome
from trajga_ros.robot.chain.kinematics import axis_rotation
from trajga_ros.robot.chain.robot import ChainRobot
from trajga_ros.robot.cloud import reduce_cloud
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.robot.scene import merge_obstacles
from trajga_ros.ros.planner import chain_markers
from visualization_msgs.msg import Marker, MarkerArray

FRAME = 'panda_link0'
#: Two revolute joints, a box link and a sphere link: a covering in a few milliseconds.
URDF = """<robot name="tiny">
  <link name="base"/>
  <link name="a"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="b"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" velocity="1"/></joint>
</robot>"""


@pytest.fixture(scope='module')
def robot() -> ChainRobot:
    return ChainRobot.from_urdf(URDF, 'base', 'b', compiled=False)


def scene() -> Obstacles:
    rotation = axis_rotation(np.array([0.0, 0.0, 1.0]), np.array(0.3))
    objects = Obstacles(
        points=np.array([[1.0, 1.0, 1.0]]),
        sphere_centers=np.array([[0.5, 0.0, 0.2]]), sphere_radii=np.array([0.07]),
        box_centers=np.array([[0.6, 0.2, 0.1]]), box_half_sizes=np.array([[0.1, 0.2, 0.3]]),
        box_rotations=rotation[None],
        cylinder_centers=np.array([[-0.5, 0.0, 0.3]]), cylinder_radii=np.array([0.04]),
        cylinder_half_lengths=np.array([0.25]), cylinder_rotations=np.eye(3)[None])
    rng = np.random.default_rng(1)
    cloud = reduce_cloud(rng.uniform([0.8, -0.5, 0.0], [0.82, 0.5, 1.0], (5000, 3)))
    # The cloud as one sphere per cell (drawn as a SPHERE_LIST) and as its boxes.
    return merge_obstacles([objects, cloud.spheres(), cloud.obstacles()])


def by_namespace(msg: MarkerArray) -> dict[str, list[Marker]]:
    grouped: dict[str, list[Marker]] = {}
    for marker in msg.markers[1:]:
        grouped.setdefault(marker.ns, []).append(marker)
    return grouped


def check_common(msg: MarkerArray) -> None:
    assert msg.markers[0].action == Marker.DELETEALL
    assert all(m.header.frame_id == FRAME for m in msg.markers)
    assert all((m.header.stamp.sec, m.header.stamp.nanosec) == (0, 0) for m in msg.markers)
    ids = Counter((m.ns, m.id) for m in msg.markers[1:])
    assert max(ids.values()) == 1
    assert [ns for ns in chain_markers.NAMESPACES if ns in by_namespace(msg)] == \
        list(dict.fromkeys(m.ns for m in msg.markers[1:]))


def test_a_success_draws_scene_coverings_and_path(robot: ChainRobot) -> None:
    joint_path = np.array([[0.0, 0.0], [0.3, 0.2], [0.6, 0.5]])
    ee_path = robot.tip_position(joint_path)
    result = fake_result(Outcome.SUCCEEDED, joint_path=joint_path, ee_path=ee_path, cost=1.1,
                         generations=3)
    msg = chain_markers.chain_plan_markers(robot, scene(), FRAME, result=result,
                                           clearance=0.03, title='request 7')
    check_common(msg)
    grouped = by_namespace(msg)
    box, *cloud_boxes = grouped['boxes']
    assert box.type == Marker.CUBE and len(cloud_boxes) >= 1
    assert_allclose([box.scale.x, box.scale.y, box.scale.z], [0.2, 0.4, 0.6])
    assert_allclose([box.pose.orientation.z, box.pose.orientation.w],
                    [np.sin(0.15), np.cos(0.15)])
    [cylinder] = grouped['cylinders']
    assert_allclose([cylinder.scale.x, cylinder.scale.y, cylinder.scale.z], [0.08, 0.08, 0.5])
    [sphere] = grouped['spheres']
    assert sphere.scale.x == pytest.approx(0.14)
    [cloud] = grouped['cloud']
    assert cloud.type == Marker.SPHERE_LIST and len(cloud.points) > chain_markers.SPHERE_LIST_FROM
    [points] = grouped['points']
    assert points.scale.x == pytest.approx(0.06) and len(points.points) == 1
    centers, radii, _ = robot.covering(joint_path[0])
    start = grouped['covering_start']
    assert len(start) == len(radii) == len(grouped['covering_goal'])
    assert_allclose([[m.pose.position.x, m.pose.position.y, m.pose.position.z] for m in start],
                    centers)
    assert_allclose([m.scale.x for m in start], 2 * radii)
    [path] = grouped['path']
    assert_allclose([[p.x, p.y, p.z] for p in path.points], ee_path)
    ends = grouped['endpoints']
    assert_allclose([ends[1].pose.position.x, ends[1].pose.position.y,
                     ends[1].pose.position.z], ee_path[-1])
    [text] = grouped['status']
    assert text.text.startswith('request 7\nSUCCEEDED')
    assert tuple(text.color.__getattribute__(c) for c in 'rgba') == \
        pytest.approx(chain_markers.COLOURS['status_ok'])
    top = max(m.pose.position.z + m.scale.z / 2 for m in start + grouped['covering_goal'])
    assert text.pose.position.z > top


def test_a_failure_shows_its_reason_and_the_given_ends(robot: ChainRobot) -> None:
    result = fake_result(Outcome.GOAL_IN_COLLISION, 'the goal configuration collides with '
                         "collision object 'table'")
    msg = chain_markers.chain_plan_markers(robot, Obstacles(), FRAME, result=result,
                                           q_start=[0.1, 0.2], q_goal=[np.nan, 0.0])
    check_common(msg)
    grouped = by_namespace(msg)
    assert 'covering_start' in grouped and 'covering_goal' not in grouped
    assert 'path' not in grouped and 'boxes' not in grouped
    [text] = grouped['status']
    assert text.type == Marker.TEXT_VIEW_FACING
    assert 'GOAL_IN_COLLISION' in text.text and "'table'" in text.text.replace('\n', ' ')
    assert text.color.r == pytest.approx(chain_markers.COLOURS['status_failed'][0])


def test_the_scene_alone_before_any_plan(robot: ChainRobot) -> None:
    msg = chain_markers.chain_plan_markers(robot, scene(), FRAME)
    check_common(msg)
    grouped = by_namespace(msg)
    assert grouped['status'][0].text == 'no plan yet'
    assert not any(ns.startswith('covering') for ns in grouped)
