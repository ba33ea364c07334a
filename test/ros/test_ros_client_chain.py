"""
Tests of ``trajga request`` for serial chains: the messages it builds, and what it sends.

First the messages without a graph (:mod:`trajga_ros.ros.client.scene_messages`): collision
objects that give back the scene, a point cloud of x, y, z FLOAT32 fields, joint and pose goals.
Then the installed ``trajga`` against a stand-in planner that records its inputs: the scene's
objects and the cloud arrive before the goal, the joint names come from ``joint_states``, and bad
options end with exit status 2 and one line on stderr.
"""

from __future__ import annotations

import os
from pathlib import Path
import subprocess
import sys
import threading
from typing import Any

from geometry_msgs.msg import PoseStamped
from hypothesis import given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Path as PathMsg
import numpy as np
from numpy.testing import assert_allclose
import pytest
from rclpy.action import ActionServer
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
import rclpy.qos
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState, PointCloud2
from shape_msgs.msg import SolidPrimitive
from support.ros_graph import RosGraph
from support.waiting import wait_for
from trajga_interfaces.action import PlanTrajectory
from trajga_interfaces.msg import CollisionObject, PlanOutcome
from trajga_ros.io.chain_scenario import load_any_scenario, rotation_matrix
from trajga_ros.io.paths import config_path
from trajga_ros.ros.client import scene_messages
from trajga_ros.ros.client.action_report import path_points
from trajga_ros.ros.client.chain_inputs import ChainRequest
from trajga_ros.ros.messages import conversions

pytestmark = pytest.mark.timeout(120)

TRAJGA = str(Path(sys.executable).parent / 'trajga')
PANDA_BOX = str(config_path('scenarios', 'arms', 'panda', 'box', '0001.yaml'))
PANDA_JOINTS = [f'panda_joint{i}' for i in range(1, 8)]


# --- messages, no graph ------------------------------------------------------------------------

@settings(max_examples=200, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(
    lambda q: np.linalg.norm(q) > 1e-2))
def test_the_quaternion_of_a_rotation_matrix_gives_the_matrix_back(q: list[float]) -> None:
    unit = np.array(q) / np.linalg.norm(q)
    found = scene_messages.quaternion_from_matrix(rotation_matrix(unit))
    assert_allclose(np.linalg.norm(found), 1.0)
    assert found[3] >= 0.0
    assert_allclose(rotation_matrix(found), rotation_matrix(unit), atol=1e-12)
    assert_allclose(np.abs(found @ unit), 1.0, atol=1e-12)  # the same rotation, sign aside


def test_collision_objects_give_back_the_scene() -> None:
    scene = load_any_scenario(PANDA_BOX)
    obstacles = scene.obstacles
    objects = scene_messages.collision_objects(obstacles, 'panda_link0', scene.name)
    assert [o.id for o in objects] == [f'panda_box_0001/box_{i}' for i in range(6)] \
        + ['panda_box_0001/cylinder_0']
    for msg in objects:
        assert msg.header.frame_id == 'panda_link0' and msg.operation == CollisionObject.ADD
        assert len(msg.primitives) == len(msg.primitive_poses) == 1
        offset = msg.primitive_poses[0]
        assert (offset.position.x, offset.position.y, offset.position.z,
                offset.orientation.w) == (0.0, 0.0, 0.0, 1.0)
    for i, msg in enumerate(objects[:6]):
        assert msg.primitives[0].type == SolidPrimitive.BOX
        assert_allclose(msg.primitives[0].dimensions, 2.0 * obstacles.box_half_sizes[i])
        where = msg.pose
        assert_allclose([where.position.x, where.position.y, where.position.z],
                        obstacles.box_centers[i])
        q = [where.orientation.x, where.orientation.y, where.orientation.z, where.orientation.w]
        assert_allclose(rotation_matrix(np.array(q)), obstacles.box_rotations[i], atol=1e-12)
    cylinder = objects[6]
    assert cylinder.primitives[0].type == SolidPrimitive.CYLINDER
    height, radius = cylinder.primitives[0].dimensions
    assert (height, radius) == pytest.approx((0.14, 0.03))
    # Points are no solids: they go into the goal.
    points = scene_messages.goal_points(obstacles)
    assert points == []


def test_a_cloud_has_xyz_float32_fields_and_gives_its_points_back() -> None:
    rng = np.random.default_rng(5)
    points = rng.uniform(-2.0, 2.0, (1000, 3))
    msg = scene_messages.point_cloud(points, 'panda_link0')
    assert [(f.name, f.offset, f.datatype, f.count) for f in msg.fields] == [
        ('x', 0, 7, 1), ('y', 4, 7, 1), ('z', 8, 7, 1)]  # 7: PointField.FLOAT32
    assert (msg.height, msg.width, msg.point_step, msg.row_step) == (1, 1000, 12, 12000)
    assert not msg.is_bigendian and msg.is_dense and msg.header.frame_id == 'panda_link0'
    assert len(msg.data) == 12000
    assert_allclose(scene_messages.cloud_points(msg), points, rtol=1e-6, atol=1e-6)
    points[3, 1] = np.nan
    assert not scene_messages.point_cloud(points, 'f').is_dense
    empty = scene_messages.point_cloud(np.zeros((0, 3)), 'f')
    assert empty.width == 0 and len(empty.data) == 0


def test_joint_and_pose_goals_fill_the_serial_arm_fields() -> None:
    scene = load_any_scenario(PANDA_BOX)
    goal = scene_messages.apply_chain_goal(
        PlanTrajectory.Goal(), ChainRequest(joints=np.arange(7) * 0.1,
                                            joint_names=tuple(PANDA_JOINTS),
                                            obstacles=scene.obstacles))
    assert list(goal.goal_joints.name) == PANDA_JOINTS
    assert_allclose(goal.goal_joints.position, np.arange(7) * 0.1)
    assert not goal.position_only
    posed = scene_messages.apply_chain_goal(
        PlanTrajectory.Goal(), ChainRequest(position=np.array([0.4, 0.0, 0.6]),
                                            frame_id='panda_link0'))
    assert posed.position_only and len(posed.goal_joints.name) == 0
    assert posed.goal.header.frame_id == 'panda_link0'
    assert (posed.goal.pose.position.x, posed.goal.pose.position.z) == (0.4, 0.6)
    oriented = scene_messages.apply_chain_goal(
        PlanTrajectory.Goal(), ChainRequest(position=np.zeros(3),
                                            orientation=np.array([1.0, 0.0, 0.0, 0.0])))
    assert not oriented.position_only and oriented.goal.pose.orientation.x == 1.0
    with pytest.raises(ValueError, match='needs as many joint names'):
        scene_messages.apply_chain_goal(PlanTrajectory.Goal(),
                                        ChainRequest(joints=np.zeros(3), joint_names=('a',)))


def test_a_path_off_the_plane_is_reported_in_three_dimensions() -> None:
    planar = conversions.ee_path_to_path([[1.0, 0.5], [0.8, 0.7]], 'base_link')
    assert path_points(planar) == [[1.0, 0.5], [0.8, 0.7]]
    spatial = PathMsg()
    for xyz in ([0.3, 0.0, 0.5], [0.4, 0.1, 0.45]):
        pose = PoseStamped()
        pose.pose = scene_messages.pose(xyz)
        spatial.poses.append(pose)
    assert path_points(spatial) == [[0.3, 0.0, 0.5], [0.4, 0.1, 0.45]]


# --- the client against a stand-in planner -----------------------------------------------------

class RecordingPlanner(Node):
    """
    A ``plan_trajectory`` server that records the goal and what had arrived before it.

    It subscribes ``collision_objects`` (reliable, transient_local) and ``obstacle_cloud``
    (sensor data) as the planner does, publishes ``joint_states`` of a Panda, and answers every
    goal with INVALID_INPUT (nothing is planned here).
    """

    def __init__(self, context: Any) -> None:
        super().__init__('trajga_planner', context=context)
        group = ReentrantCallbackGroup()
        self.lock = threading.Lock()
        self.objects: list[CollisionObject] = []
        self.clouds: list[PointCloud2] = []
        self.goals: list[tuple[Any, int, int]] = []  # goal, objects and clouds before it
        latched = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.create_subscription(CollisionObject, 'collision_objects', self._object, latched,
                                 callback_group=group)
        self.create_subscription(PointCloud2, 'obstacle_cloud', self._cloud,
                                 rclpy.qos.qos_profile_sensor_data, callback_group=group)
        self._states = self.create_publisher(JointState, 'joint_states', 10)
        self.create_timer(0.05, self._publish_state, callback_group=group)
        self._server = ActionServer(self, PlanTrajectory, 'plan_trajectory', self._execute,
                                    callback_group=group)

    def _object(self, msg: CollisionObject) -> None:
        with self.lock:
            self.objects.append(msg)

    def _cloud(self, msg: PointCloud2) -> None:
        with self.lock:
            self.clouds.append(msg)

    def _publish_state(self) -> None:
        self._states.publish(JointState(name=PANDA_JOINTS, position=[0.0] * 7))

    def _execute(self, handle: Any) -> Any:
        with self.lock:
            self.goals.append((handle.request, len(self.objects), len(self.clouds)))
        handle.abort()
        result = PlanTrajectory.Result()
        result.outcome = PlanOutcome(code=PlanOutcome.INVALID_INPUT, name='INVALID_INPUT',
                                     reason='a stand-in: nothing is planned')
        return result

    def destroy_node(self) -> None:
        self._server.destroy()
        super().destroy_node()


def trajga(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([TRAJGA, 'request', *args], capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL, env=os.environ.copy())


def test_the_scene_and_the_cloud_reach_the_planner_before_the_goal(ros_graph: RosGraph,
                                                                   tmp_path: Path) -> None:
    planner = ros_graph.add(RecordingPlanner(ros_graph.context))
    rng = np.random.default_rng(11)
    cloud = rng.uniform(0.3, 0.6, (5000, 3))
    np.save(tmp_path / 'wall.npy', cloud)
    done = trajga('--plan-only', '--scene', PANDA_BOX, '--cloud', str(tmp_path / 'wall.npy'),
                  '--json', '--wait', '20')
    assert done.returncode == 2, done.stderr  # INVALID_INPUT, the stand-in's answer
    assert wait_for(lambda: planner.goals)
    [(goal, objects_before, clouds_before)] = planner.goals
    assert objects_before == 7 and clouds_before >= 1
    assert list(goal.goal_joints.name) == PANDA_JOINTS
    scene = load_any_scenario(PANDA_BOX)
    assert_allclose(goal.goal_joints.position, scene.target_joints)
    assert {o.id for o in planner.objects} == {f'panda_box_0001/box_{i}' for i in range(6)} \
        | {'panda_box_0001/cylinder_0'}
    assert all(o.header.frame_id == 'panda_link0' for o in planner.objects)
    received = scene_messages.cloud_points(planner.clouds[0])
    assert_allclose(received, cloud, rtol=1e-6, atol=1e-6)
    assert planner.clouds[0].header.frame_id == 'panda_link0'


def test_joint_names_of_a_joint_goal_come_from_joint_states(ros_graph: RosGraph) -> None:
    planner = ros_graph.add(RecordingPlanner(ros_graph.context))
    values = [str(0.1 * i) for i in range(7)]
    done = trajga('--plan-only', '--joints', *values, '--wait', '20')
    assert done.returncode == 2, done.stderr
    assert wait_for(lambda: planner.goals)
    goal = planner.goals[0][0]
    assert list(goal.goal_joints.name) == PANDA_JOINTS
    assert_allclose(goal.goal_joints.position, [0.1 * i for i in range(7)])
    # As many values as the arm has joints, or --joint-names: refused before any goal.
    refused = trajga('--plan-only', '--joints', '0.1', '0.2', '--wait', '20')
    assert refused.returncode == 2 and refused.stdout == ''
    assert refused.stderr.startswith('trajga: error: ') and '--joint-names' in refused.stderr
    assert len(planner.goals) == 1
    posed = trajga('--execute', '--pose', '0.4', '0', '0.6', '1', '0', '0', '0',
                   '--frame-id', 'panda_link0', '--wait', '20')
    assert posed.returncode == 2
    assert wait_for(lambda: len(planner.goals) == 2)
    goal = planner.goals[1][0]
    assert goal.execute and not goal.position_only and len(goal.goal_joints.name) == 0
    assert (goal.goal.pose.position.x, goal.goal.pose.orientation.x) == (0.4, 1.0)


@pytest.mark.parametrize('words, message', [
    (['--joints', '0.1'], '--joints needs --plan-only or --execute'),
    (['--plan-only', '--pose', '1', '2'], '--pose takes x y z'),
    (['--plan-only', '--cloud', '/no/such.npy', '--joints', '0'], '--cloud /no/such.npy'),
    (['--plan-only', '--scene', '/no/such.yaml'], '/no/such.yaml'),
])
def test_bad_chain_options_end_with_status_2_and_one_line(words: list[str],
                                                          message: str) -> None:
    done = trajga(*words, timeout=30.0)
    assert done.returncode == 2
    assert done.stdout == ''
    assert done.stderr.startswith('trajga: error: ') and message in done.stderr
    assert done.stderr.count('\n') == 1
