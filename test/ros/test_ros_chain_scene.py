"""
The Panda planner among collision objects: the scene inputs wired into the node (issue 19).

A MotionBenchMaker scene (``config/scenarios/arms/panda/box/0001.yaml``, whose straight joint
line hits its boxes) goes out as ``trajga_interfaces/CollisionObject`` messages on
``collision_objects`` (latched, before or after the planner starts) or inside the request; the
plan must go around it, held against the scene by the independent checker (Pinocchio + coal on
the URDF's meshes); a malformed object in a request is refused with its index, and the node
keeps serving; the two-link arm refuses collision objects. A box published while the Panda
moves, on the rest of its path, stops it and it replans and arrives (every executed sample
checked); a point cloud of a wall is planned around.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import PointCloud2
from shape_msgs.msg import SolidPrimitive
from support.panda_node import (
    GOAL,
    joint_goal,
    JOINTS,
    PANDA,
    panda_arm,
    READY,
    reference_robot,
    start_panda,
)
from support.ros_graph import LATCHED, RosGraph
from support.waiting import wait_for
from trajga_interfaces.action import PlanTrajectory
from trajga_interfaces.msg import CollisionObject
from trajga_interfaces.srv import ComputeTrajectory
from trajga_ros.io.chain_scenario import load_any_scenario
from trajga_ros.io.paths import config_path
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.ros.client.scene_messages import collision_objects, point_cloud
from trajga_ros.ros.messages import conversions

from benchmarks.chain_check import check_path

pytestmark = pytest.mark.ros

SCENE = config_path('scenarios', 'arms', 'panda', 'box', '0001.yaml')


def scene() -> Any:
    return load_any_scenario(SCENE)


def request(scenario: Any, **fields: Any) -> ComputeTrajectory.Request:
    """Build a plan-only request from the scene's start to its joint target (names reversed)."""
    msg = ComputeTrajectory.Request()
    msg.start_joints.name = JOINTS[::-1]
    msg.start_joints.position = [float(v) for v in scenario.start[::-1]]
    msg.goal_joints.name = JOINTS[::-1]
    msg.goal_joints.position = [float(v) for v in scenario.target_joints[::-1]]
    msg.use_current_state = False
    msg.max_planning_time = 5.0
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


def checked(scenario: Any, joint_path: np.ndarray) -> Any:
    spec = scenario.robot
    return check_path(str(spec.urdf), str(spec.srdf), list(spec.joints),
                      dict(spec.fixed_joints), spec.base_link, scenario.obstacles, joint_path,
                      scenario.clearance)


@pytest.fixture
def panda(ros_graph: RosGraph) -> tuple[Any, Any]:
    """Start a Panda planner (URDF and SRDF latched) and a client; send no scene yet."""
    planner, client, _ = start_panda(ros_graph)
    return planner, client


def test_latched_collision_objects_are_planned_around(panda: Any) -> None:
    planner, client = panda
    scenario = scene()
    # The straight joint line hits the boxes: the objects must reach the plan.
    straight = np.array([scenario.start, scenario.target_joints])
    assert not checked(scenario, straight).ok
    objects = collision_objects(scenario.obstacles, 'panda_link0', prefix='shelf')
    publisher = client.create_publisher(CollisionObject, 'collision_objects', LATCHED)
    for msg in objects:
        publisher.publish(msg)
    assert wait_for(lambda: len(planner._scene.object_ids()) == len(objects)), \
        planner._scene.object_ids()
    response = client.compute(request(scenario), timeout=60.0)
    assert response.outcome.name == 'SUCCEEDED', response.outcome
    assert list(response.trajectory.joint_names) == JOINTS
    q = conversions.trajectory_from_msg(response.trajectory, JOINTS).q
    np.testing.assert_allclose(q[0], scenario.start, atol=1e-9)
    np.testing.assert_allclose(q[-1], scenario.target_joints, atol=1e-6)
    verdict = checked(scenario, q)
    assert verdict.ok, verdict.reason
    # The picture shows the scene's boxes and the plan.
    assert wait_for(lambda: any(
        {m.ns for m in markers.markers} >= {'boxes', 'cylinders', 'path'}
        for markers in client.markers))


def test_a_requests_own_objects_count_and_a_bad_one_is_refused(panda: Any) -> None:
    planner, client = panda
    scenario = scene()
    objects = collision_objects(scenario.obstacles, 'panda_link0', prefix='request')
    bad = collision_objects(scenario.obstacles, 'panda_link0', prefix='bad')[0]
    bad.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.1, 0.1])]
    response = client.compute(request(scenario, collision_objects=[bad]), timeout=60.0)
    assert response.outcome.name == 'INVALID_INPUT'
    assert 'collision_objects[0]' in response.outcome.reason, response.outcome.reason
    # Only the request's objects (the topic has none): planned around them, still serving.
    response = client.compute(request(scenario, collision_objects=objects,
                                      ignore_obstacles_topic=True), timeout=60.0)
    assert response.outcome.name == 'SUCCEEDED', response.outcome
    q = conversions.trajectory_from_msg(response.trajectory, JOINTS).q
    assert checked(scenario, q).ok
    assert planner._scene.object_ids() == []  # a request's objects are its own


def test_the_two_link_arm_refuses_collision_objects(ros_graph: RosGraph) -> None:
    ros_graph.planner()
    client = ros_graph.client()
    msg = ComputeTrajectory.Request()
    msg.goal.pose.position.x, msg.goal.pose.position.y = 0.5, 1.2
    msg.start.pose.position.x, msg.start.pose.position.y = 1.2, 0.5
    msg.collision_objects = collision_objects(scene().obstacles, 'base_link')[:1]
    response = client.compute(msg, timeout=60.0)
    assert response.outcome.name == 'INVALID_INPUT'
    assert 'serial arm' in response.outcome.reason


def far_goal_and_point() -> tuple[np.ndarray, np.ndarray]:
    """Return a joint goal far from READY, and the hand's position 70 % of the way there (m)."""
    far = np.array([2.0] + GOAL[1:])
    point = reference_robot().tip_position(np.array(READY) + 0.7 * (far - np.array(READY)))
    return far, point


def panda_checked(q_path: np.ndarray, obstacles: Obstacles) -> Any:
    """Hold a Panda joint path against ``obstacles`` with the independent checker."""
    return check_path(str(PANDA / 'panda.urdf'), str(PANDA / 'panda.srdf'), JOINTS, {},
                      'panda_link0', obstacles, q_path, 0.0)


def test_a_box_published_mid_motion_stops_the_chain_and_it_replans(
        panda: Any, ros_graph: RosGraph) -> None:
    planner, client = panda
    # Played at half speed (any slower misses the execution monitor's arrival bound, the
    # trajectory's duration + 2 s), the box published at 5 % of the motion: still far ahead of
    # the arm when a busy machine delivers it late.
    arm = panda_arm(ros_graph, 0.5)
    assert wait_for(lambda: client.latest_state() is not None)
    far, point = far_goal_and_point()
    box = Obstacles(box_centers=point[None, :], box_half_sizes=np.full((1, 3), 0.01),
                    box_rotations=np.eye(3)[None])
    assert not panda_checked(np.array([READY, far]), box).ok  # the box is on the way
    publisher = client.create_publisher(CollisionObject, 'collision_objects', LATCHED)
    record = client.send_goal(joint_goal(PlanTrajectory.Goal, far.tolist(), execute=True,
                                         replan=True))
    record.wait_feedback(lambda f: f.state == 'EXECUTING' and f.progress >= 0.05)
    for msg in collision_objects(box, 'panda_link0', prefix='late'):
        publisher.publish(msg)
    status, result = record.result(120.0)
    assert result.outcome.name == 'SUCCEEDED', result.outcome
    assert result.executed and result.replans >= 1
    assert record.feedbacks('REPLANNING')
    assert np.max(np.abs(arm.state.q - far)) <= planner.settings.goal_tolerance
    with client.lock:
        executed = np.array([conversions.joint_state_positions(msg, JOINTS)[0]
                             for _, msg in client.joint_states])
    verdict = panda_checked(executed, box)
    assert verdict.ok, verdict.reason


def test_a_point_cloud_of_a_wall_is_planned_around(panda: Any) -> None:
    planner, client = panda
    far, point = far_goal_and_point()
    # A wall of points, 12 x 12 cm at 1 cm, through the hand's straight way (and NaN returns).
    grid = np.stack(np.meshgrid(np.linspace(-0.06, 0.06, 13), np.linspace(-0.06, 0.06, 13)),
                    axis=-1).reshape(-1, 2)
    wall = np.column_stack([np.full(len(grid), point[0]), point[1] + grid[:, 0],
                            point[2] + grid[:, 1]])
    assert not panda_checked(np.array([READY, far]), Obstacles(points=wall)).ok
    cloud = point_cloud(np.vstack([wall, [[np.nan, 0.0, 0.0]]]), 'panda_link0')
    publisher = client.create_publisher(PointCloud2, 'obstacle_cloud', qos_profile_sensor_data)
    assert wait_for(lambda: publisher.get_subscription_count() >= 1)

    def received() -> bool:
        publisher.publish(cloud)  # best effort: sent again until the planner holds it
        return planner._scene.cloud is not None
    assert wait_for(received)
    msg = ComputeTrajectory.Request()
    msg.start_joints.name, msg.start_joints.position = JOINTS, list(READY)
    msg.goal_joints.name, msg.goal_joints.position = JOINTS, [float(v) for v in far]
    response = client.compute(msg, timeout=60.0)
    assert response.outcome.name == 'SUCCEEDED', response.outcome
    q = conversions.trajectory_from_msg(response.trajectory, JOINTS).q
    verdict = panda_checked(q, Obstacles(points=wall))
    assert verdict.ok, verdict.reason
