"""
The Panda planner among collision objects: the scene inputs wired into the node (issue 19).

A MotionBenchMaker scene (``config/scenarios/arms/panda/box/0001.yaml``, whose straight joint
line hits its boxes) goes out as ``trajga_interfaces/CollisionObject`` messages on
``collision_objects`` (latched, before or after the planner starts) or inside the request; the
plan must go around it, held against the scene by the independent checker (Pinocchio + coal on
the URDF's meshes); a malformed object in a request is refused with its index, and the node
keeps serving; the two-link arm refuses collision objects.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from shape_msgs.msg import SolidPrimitive
from std_msgs.msg import String
from support.panda import JOINTS, MODEL_WAIT, PANDA_PARAMETERS, panda_srdf, panda_urdf
from support.ros_graph import LATCHED, RosGraph
from support.waiting import wait_for
from trajga_interfaces.msg import CollisionObject
from trajga_interfaces.srv import ComputeTrajectory
from trajga_ros.io.chain_scenario import load_any_scenario
from trajga_ros.io.paths import config_path
from trajga_ros.ros.client.scene_messages import collision_objects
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
    planner = ros_graph.planner(**PANDA_PARAMETERS)
    client = ros_graph.client()
    semantic = client.create_publisher(String, 'robot_description_semantic', LATCHED)
    semantic.publish(String(data=panda_srdf()))
    description = client.create_publisher(String, 'robot_description', LATCHED)
    client.publish(description, String(data=panda_urdf()))
    assert wait_for(lambda: planner.chain_arm is not None and
                    planner.chain_arm.source.srdf_given, timeout=MODEL_WAIT), \
        planner.arm_summary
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
