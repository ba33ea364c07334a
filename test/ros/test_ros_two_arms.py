"""
Two arms of different kinds at once, launch-free: the paper's two-link arm and a Panda.

Each arm is a planner and a fake arm in a namespace of its own (``/arm1``: the shipped files'
two-link arm; ``/arm2``: a Panda whose fake arm publishes its URDF, its SRDF latched by the
test as MoveIt's move_group would). One goal each, sent together and executed together: the
two-link arm's target among the paper's obstacle, a Panda joint goal among point obstacles
near its way. Nothing crosses between the namespaces (each fake arm accepts one trajectory and
refuses none), and every ``joint_states`` sample the Panda published while it moved is held
against its obstacles by the independent checker (benchmarks/chain_check: Pinocchio and coal
on the URDF's meshes, continuous between samples, self-collision included).
"""

from __future__ import annotations

import threading
from typing import Any

from geometry_msgs.msg import Point
import numpy as np
from numpy.testing import assert_allclose
import pytest
from rclpy.action import ActionClient
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from support.ros_graph import LATCHED, RosGraph
from support.waiting import wait_for
from trajga_interfaces.action import PlanTrajectory
from trajga_ros.io.paths import config_path
from trajga_ros.robot.chain.robot import ChainRobot
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.ros.client.demo_setup import urdf_text
from trajga_ros.ros.fake_arm.fake_arm_node import FakeArmNode
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.planner.planner_node import PlannerNode

from benchmarks.chain_check import check_path

pytestmark = pytest.mark.timeout(240)

PANDA = config_path('robots', 'panda')
JOINTS = [f'panda_joint{i}' for i in range(1, 8)]
READY = np.array([0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785])
GOAL = np.array([0.5, -0.4, 0.2, -2.0, 0.1, 1.8, 0.6])
#: Seconds the Panda's model may take (from the covering cache, `make kernels`: far less).
MODEL_WAIT = 120.0
PANDA_PLANNER = {'frame_id': 'panda_link0', 'tip_link': 'panda_hand', 'clearance': 0.005,
                 'max_planning_time': 10.0, 'seed': 5}
#: The paper's case 1 (config/fake_arm.yaml starts the two-link arm at its start).
PAPER_TARGET, PAPER_OBSTACLE = (-1.8, 0.2), (-0.2, 1.5)


def panda_obstacles() -> np.ndarray:
    """Points 8 cm off the tip's and the elbow's straight-line way (m, panda_link0)."""
    robot = ChainRobot.from_urdf(str(PANDA / 'panda.urdf'), 'panda_link0', 'panda_hand',
                                 srdf=str(PANDA / 'panda.srdf'))
    middle = 0.5 * (READY + GOAL)
    tip, _ = robot.tip_pose(middle)
    return np.array([tip + [0.0, 0.0, 0.08], tip + [0.0, 0.08, 0.0]])


class ArmWatcher(Node):
    """Send one goal in a namespace and record the arm's joint_states there."""

    def __init__(self, context: Any, namespace: str) -> None:
        super().__init__('watcher', namespace=namespace, context=context)
        self.lock = threading.Lock()
        self.states: list[JointState] = []
        self.create_subscription(JointState, 'joint_states', self._state, 100)
        self.action = ActionClient(self, PlanTrajectory, 'plan_trajectory')
        self.result: Any = None
        self.sent_at = 0

    def _state(self, msg: JointState) -> None:
        with self.lock:
            self.states.append(msg)

    def send(self, goal: Any) -> None:
        with self.lock:
            self.sent_at = len(self.states)
        future = self.action.send_goal_async(goal)
        future.add_done_callback(self._accepted)

    def _accepted(self, future: Any) -> None:
        handle = future.result()
        assert handle.accepted
        handle.get_result_async().add_done_callback(
            lambda done: setattr(self, 'result', done.result().result))

    def executed(self, names: list[str]) -> np.ndarray:
        """Return the positions of ``names`` in every sample since the goal (rad), in order."""
        with self.lock:
            states = self.states[self.sent_at:]
        rows = []
        for state in states:
            where = {name: i for i, name in enumerate(state.name)}
            rows.append([state.position[where[name]] for name in names])
        return np.array(rows)

    def destroy_node(self) -> None:
        self.action.destroy()
        super().destroy_node()


def test_a_two_link_arm_and_a_panda_execute_a_goal_each_at_once(ros_graph: RosGraph) -> None:
    context = ros_graph.context
    ros_graph.add(PlannerNode(namespace='/arm1', context=context))
    arm1 = ros_graph.add(_fake_arm(context, '/arm1', time_scale=5.0, publish_rate=100.0))
    planner2 = ros_graph.add(PlannerNode(namespace='/arm2', context=context,
                                         parameter_overrides=_parameters(PANDA_PLANNER)))
    arm2 = ros_graph.add(_fake_arm(
        context, '/arm2', robot_description=urdf_text(PANDA / 'panda.urdf'),
        initial_positions=READY.tolist(), time_scale=3.0, publish_rate=100.0))
    semantic = ros_graph.add(Node('semantic', namespace='/arm2', context=context))
    semantic.create_publisher(String, 'robot_description_semantic', LATCHED).publish(
        String(data=(PANDA / 'panda.srdf').read_text(encoding='utf-8')))
    assert wait_for(lambda: planner2.chain_arm is not None
                    and planner2.chain_arm.source.srdf_given, timeout=MODEL_WAIT), \
        planner2.arm_summary
    watchers = [ros_graph.add(ArmWatcher(context, ns)) for ns in ('/arm1', '/arm2')]
    assert wait_for(lambda: all(w.action.server_is_ready() and w.states for w in watchers))

    planar = PlanTrajectory.Goal(use_current_state=True, execute=True)
    planar.goal = conversions.pose_stamped(PAPER_TARGET, 'base_link')
    planar.obstacles = [Point(x=PAPER_OBSTACLE[0], y=PAPER_OBSTACLE[1], z=0.0)]
    points = panda_obstacles()
    panda = PlanTrajectory.Goal(use_current_state=True, execute=True)
    panda.goal_joints = JointState(name=JOINTS[::-1], position=GOAL[::-1].tolist())
    panda.obstacles = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in points]
    for watcher, goal in zip(watchers, (planar, panda)):
        watcher.send(goal)
    assert wait_for(lambda: all(w.result is not None for w in watchers), timeout=180.0)

    results = [w.result for w in watchers]
    for result in results:
        assert result.outcome.name == 'SUCCEEDED', result.outcome.reason
        assert result.executed
    assert list(results[0].trajectory.joint_names) == ['joint1', 'joint2']
    assert list(results[1].trajectory.joint_names) == JOINTS
    # Each arm took its own trajectory and nobody else's.
    assert (arm1.accepted_count, arm1.rejected_count) == (1, 0)
    assert (arm2.accepted_count, arm2.rejected_count) == (1, 0)
    assert_allclose(arm2.state.q, GOAL, atol=1e-3)
    x, y = conversions.path_to_points(results[0].path)[-1]
    assert np.hypot(x - PAPER_TARGET[0], y - PAPER_TARGET[1]) < 1e-3

    executed = watchers[1].executed(JOINTS)
    assert len(executed) > 20
    moving = np.max(np.abs(executed - READY), axis=1) > 1e-6
    assert moving.any()
    verdict = check_path(str(PANDA / 'panda.urdf'), str(PANDA / 'panda.srdf'), JOINTS, {},
                         'panda_link0', Obstacles(points=points), executed, 0.0)
    assert verdict.ok, (verdict.reason, verdict.segment, verdict.configuration)


def _parameters(values: dict[str, Any]) -> list[Parameter]:
    return [Parameter(name, value=value) for name, value in values.items()]


def _fake_arm(context: Any, namespace: str, **values: Any) -> FakeArmNode:
    return FakeArmNode(namespace=namespace, context=context,
                       parameter_overrides=_parameters(values))
