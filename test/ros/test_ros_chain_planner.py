"""
The planner node with a serial arm from robot_description: the shipped Panda (issue 19).

The Panda's URDF goes out on ``robot_description`` with its mesh names made absolute (a URDF on
a topic has no directory), its SRDF on ``robot_description_semantic``; the node then plans for
its seven joints through ``compute_trajectory`` and ``plan_trajectory``: joint goals, tip pose
goals, a missing joint in ``joint_states``, a bad URDF after it. The covering cache holds the
shipped Panda's coverings (``make kernels``), so its model is built in a fraction of a second.
"""

from __future__ import annotations

import re
import threading
from typing import Any

from geometry_msgs.msg import Point, PoseStamped
import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from support.ros_graph import LATCHED, RosGraph
from support.urdfs import other_arm_urdf
from support.waiting import WAIT, wait_for
from trajga_interfaces.action import PlanTrajectory
from trajga_interfaces.srv import ComputeTrajectory
from trajga_ros.io.paths import config_path
from trajga_ros.robot.chain.robot import ChainRobot
from trajga_ros.ros.messages import conversions

PANDA = config_path('robots', 'panda')
JOINTS = [f'panda_joint{i}' for i in range(1, 8)]
READY = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]
GOAL = [0.5, -0.4, 0.2, -2.0, 0.1, 1.8, 0.6]
#: Seconds the Panda's model may take to be ready (from the covering cache: well below 1 s).
MODEL_WAIT = 120.0
PANDA_PARAMETERS = {'frame_id': 'panda_link0', 'tip_link': 'panda_hand', 'clearance': 0.005,
                    'max_joint_state_age': 0.0,
                    'max_planning_time': 5.0, 'seed': 3}


def panda_urdf() -> str:
    """Return the shipped Panda's URDF with every mesh name absolute (``file://``)."""
    text = (PANDA / 'panda.urdf').read_text(encoding='utf-8')
    return re.sub(r'filename="(?!/|file://|package://)([^"]+)"',
                  lambda m: f'filename="file://{(PANDA / m.group(1)).resolve()}"', text)


def panda_srdf() -> str:
    return (PANDA / 'panda.srdf').read_text(encoding='utf-8')


def reference_robot() -> ChainRobot:
    """Read the same Panda from its file, for the checks."""
    return ChainRobot.from_urdf(str(PANDA / 'panda.urdf'), 'panda_link0', 'panda_hand',
                                srdf=str(PANDA / 'panda.srdf'))


def joint_state(names: list[str], values: list[float]) -> JointState:
    return JointState(name=list(names), position=[float(v) for v in values])


def arm_state(client: Any, q: list[float]) -> JointState:
    """Build the arm's state: joints shuffled, with joints that are not planned."""
    names = ['panda_finger_joint1', 'other_robot_joint'] + JOINTS[::-1]
    return joint_state(names, [0.0, 1.0] + list(q)[::-1])


@pytest.fixture
def panda(ros_graph: RosGraph) -> tuple[Any, Any, Any]:
    """Start a planner given the Panda on robot_description (with its SRDF), and a client."""
    planner = ros_graph.planner(**PANDA_PARAMETERS)
    client = ros_graph.client()
    semantic = client.create_publisher(String, 'robot_description_semantic', LATCHED)
    semantic.publish(String(data=panda_srdf()))
    description = client.create_publisher(String, 'robot_description', LATCHED)
    client.publish(description, String(data=panda_urdf()))
    assert wait_for(lambda: planner.chain_arm is not None and
                    planner.chain_arm.source.srdf_given, timeout=MODEL_WAIT), \
        planner.arm_summary
    states = client.create_publisher(JointState, 'joint_states', 10)
    client.publish(states, arm_state(client, READY))
    return planner, client, (description, states)


def joint_goal(cls: Any, q: list[float], **fields: Any) -> Any:
    msg = cls()
    msg.goal_joints = joint_state(JOINTS[::-1], list(q)[::-1])  # any order
    msg.use_current_state = True
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


def pose_goal(cls: Any, q: list[float], position_only: bool = False, frame: str = '',
              **fields: Any) -> Any:
    """Build a goal at the tip pose of ``q`` (the reference robot's forward kinematics)."""
    position, quaternion = reference_robot().tip_pose(np.array(q))
    msg = cls()
    msg.goal = PoseStamped()
    msg.goal.header.frame_id = frame
    p, o = msg.goal.pose.position, msg.goal.pose.orientation
    p.x, p.y, p.z = (float(v) for v in position)
    o.x, o.y, o.z, o.w = (float(v) for v in quaternion)
    msg.position_only = position_only
    msg.use_current_state = True
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


def check_plan(response: Any, q_start: list[float]) -> np.ndarray:
    """Check a chain plan's trajectory (the planned joints' names) and path; return its end."""
    assert response.outcome.name == 'SUCCEEDED', response.outcome
    trajectory = conversions.trajectory_from_msg(response.trajectory, JOINTS)
    assert list(response.trajectory.joint_names) == JOINTS
    np.testing.assert_allclose(trajectory.q[0], q_start, atol=1e-9)
    np.testing.assert_allclose(trajectory.qd[-1], 0.0, atol=1e-9)
    robot = reference_robot()
    path = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z]
                     for p in response.path.poses])
    assert response.path.header.frame_id == 'panda_link0'
    np.testing.assert_allclose(path[0], robot.tip_position(np.array(q_start)), atol=1e-6)
    np.testing.assert_allclose(path[-1], robot.tip_position(trajectory.q[-1]), atol=1e-6)
    assert response.cost > 0.0
    return trajectory.q[-1]


def test_a_joint_goal_is_planned_through_the_service(panda: Any) -> None:
    planner, client, _ = panda
    assert 'panda' in planner.arm_summary and 'panda_hand' in planner.arm_summary
    response = client.compute(joint_goal(ComputeTrajectory.Request, GOAL), timeout=60.0)
    end = check_plan(response, READY)
    np.testing.assert_allclose(end, GOAL, atol=1e-9)


def test_a_pose_goal_is_planned_with_and_without_orientation(panda: Any) -> None:
    planner, client, _ = panda
    robot = reference_robot()
    target, quaternion = robot.tip_pose(np.array(GOAL))
    response = client.compute(pose_goal(ComputeTrajectory.Request, GOAL, frame='panda_link0'),
                              timeout=60.0)
    end = check_plan(response, READY)
    reached, turned = robot.tip_pose(end)
    assert np.linalg.norm(reached - target) < 1e-3
    assert abs(abs(float(np.dot(turned, quaternion))) - 1.0) < 1e-3
    loose = client.compute(pose_goal(ComputeTrajectory.Request, GOAL, position_only=True),
                           timeout=60.0)
    assert np.linalg.norm(robot.tip_position(check_plan(loose, READY)) - target) < 1e-3


def test_a_goal_through_the_action_is_planned_and_its_feedback_comes(panda: Any) -> None:
    planner, client, _ = panda
    record = client.send_goal(joint_goal(PlanTrajectory.Goal, GOAL))
    status, result = record.result()
    assert result.outcome.name == 'SUCCEEDED', result.outcome
    check_plan(result, READY)
    assert record.feedbacks('PLANNING')
    pose = client.send_goal(pose_goal(PlanTrajectory.Goal, GOAL, position_only=True))
    _, result = pose.result()
    check_plan(result, READY)


def test_bad_goals_are_refused_with_the_reason(panda: Any) -> None:
    planner, client, _ = panda
    goal = joint_goal(ComputeTrajectory.Request, GOAL)
    goal.goal_joints.position[0] = float('nan')
    response = client.compute(goal)
    assert response.outcome.name == 'INVALID_INPUT' and 'non-finite' in response.outcome.reason
    far = pose_goal(ComputeTrajectory.Request, GOAL, position_only=True)
    far.goal.pose.position.x = 3.0  # beyond the Panda's reach
    response = client.compute(far, timeout=60.0)
    assert response.outcome.name == 'GOAL_UNREACHABLE', response.outcome
    assert 'mm of the position' in response.outcome.reason
    framed = pose_goal(ComputeTrajectory.Request, GOAL, frame='map')
    response = client.compute(framed)
    assert response.outcome.name == 'INVALID_INPUT'
    assert "frame 'map'" in response.outcome.reason
    partial = joint_goal(ComputeTrajectory.Request, GOAL)
    partial.goal_joints = joint_state(JOINTS[:6], GOAL[:6])
    response = client.compute(partial)
    assert response.outcome.name == 'INVALID_INPUT'
    assert 'panda_joint7' in response.outcome.reason
    # A start in collision names the pair: obstacle points at the hand.
    hand = reference_robot().tip_position(np.array(READY))
    blocked = joint_goal(ComputeTrajectory.Request, GOAL)
    blocked.obstacles = [Point(x=float(hand[0]), y=float(hand[1]), z=float(hand[2]))]
    response = client.compute(blocked, timeout=60.0)
    assert response.outcome.name == 'START_IN_COLLISION', response.outcome
    assert 'panda_hand - point 1' in response.outcome.reason, response.outcome.reason


def test_a_missing_joint_in_joint_states_is_start_state_stale(panda: Any) -> None:
    planner, client, (_, states) = panda
    client.publish(states, joint_state(JOINTS[:5] + ['panda_finger_joint1'],
                                       READY[:5] + [0.0]))
    response = client.compute(joint_goal(ComputeTrajectory.Request, GOAL))
    assert response.outcome.name == 'START_STATE_STALE', response.outcome
    assert "'panda_joint6', 'panda_joint7'" in response.outcome.reason
    # start_joints (with use_current_state false) needs no joint_states.
    given = joint_goal(ComputeTrajectory.Request, GOAL, use_current_state=False)
    given.start_joints = joint_state(JOINTS, READY)
    check_plan(client.compute(given, timeout=60.0), READY)


def test_a_bad_urdf_keeps_the_panda_and_a_two_link_urdf_takes_over(panda: Any) -> None:
    planner, client, (description, _) = panda
    arm, refused = planner.chain_arm, planner._chain.refused
    client.publish(description, String(data='<robot name="nothing"/>'))
    broken = panda_urdf().replace('name="panda_hand"', 'name="no_hand"')
    client.publish(description, String(data=broken))
    assert wait_for(lambda: planner._chain.refused == refused + 2)
    assert planner.chain_arm is arm
    check_plan(client.compute(joint_goal(ComputeTrajectory.Request, GOAL), timeout=60.0), READY)
    # The two-link services refuse while a serial arm is planned for.
    response = client.call(client.latest_client, Trigger.Request())
    assert not response.success and 'two-link arm only' in response.message
    # A planar two-link URDF (with the frames of this node) brings back today's planner.
    two_link = other_arm_urdf(1.0, 1.0).replace('"base_link"', '"panda_link0"') \
        .replace('"tool0"', '"panda_hand"')
    client.publish(description, String(data=two_link))
    assert wait_for(lambda: planner.chain_arm is None, timeout=WAIT)
    assert planner.settings.geometry_source.startswith('robot_description: ')
    assert planner.arm_summary.startswith('two-link arm')


def test_a_missing_mesh_is_refused_after_the_build_and_the_arm_stays(panda: Any) -> None:
    planner, client, (description, _) = panda
    arm, refused = planner.chain_arm, planner._chain.refused
    missing = panda_urdf().replace('link0.obj', 'no_such_mesh.obj')
    client.publish(description, String(data=missing))
    assert wait_for(lambda: planner._chain.refused == refused + 1, timeout=MODEL_WAIT)
    assert planner.chain_arm is arm
    assert 'building' not in planner.arm_summary


def panda_arm(ros_graph: RosGraph, time_scale: float) -> Any:
    """
    Start a fake arm with the Panda's seven joints at READY (no URDF: joint names given).

    Its start tolerance takes a stop that arrives late on a busy machine (as the two-link
    arm's replanning tests do).
    """
    return ros_graph.fake_arm(joint_names=JOINTS, initial_positions=READY,
                              time_scale=time_scale, publish_rate=100.0, start_tolerance=0.2)


def test_an_executed_goal_moves_the_arm_to_the_goal(panda: Any, ros_graph: RosGraph) -> None:
    planner, client, _ = panda
    arm = panda_arm(ros_graph, 10.0)
    assert wait_for(lambda: client.latest_state() is not None)
    record = client.send_goal(joint_goal(PlanTrajectory.Goal, GOAL, execute=True, replan=True))
    status, result = record.result()
    assert result.outcome.name == 'SUCCEEDED', result.outcome
    assert result.executed and result.replans == 0  # replan: executed without (logged)
    assert np.max(np.abs(arm.state.q - np.array(GOAL))) <= planner.settings.goal_tolerance
    assert list(client.trajectories[-1].joint_names) == JOINTS
    # From where it stopped, a pose goal back to READY (orientation counted).
    status, result = client.send_goal(pose_goal(PlanTrajectory.Goal, READY,
                                                execute=True)).result()
    assert result.outcome.name == 'SUCCEEDED' and result.executed, result.outcome
    reached = reference_robot().tip_position(arm.state.q)
    assert np.linalg.norm(reached - reference_robot().tip_position(np.array(READY))) < 2e-3


def test_a_cancel_while_executing_stops_the_chain(panda: Any, ros_graph: RosGraph) -> None:
    planner, client, _ = panda
    arm = panda_arm(ros_graph, 1.0)
    assert wait_for(lambda: client.latest_state() is not None)
    far = [2.0] + GOAL[1:]  # joint 1 turns 2 rad: a motion of some seconds
    record = client.send_goal(joint_goal(PlanTrajectory.Goal, far, execute=True))
    record.wait_feedback(lambda f: f.state == 'EXECUTING' and f.progress >= 0.2)
    record.cancel()
    status, result = record.result(10.0)
    assert result.outcome.name == 'CANCELED' and not result.executed, result.outcome
    assert 'the arm was stopped along its path' in result.outcome.reason, result.outcome.reason
    assert wait_for(lambda: len(client.trajectories) == 2), 'no stop was sent'
    stop = client.trajectories[1]
    assert list(stop.joint_names) == JOINTS
    assert wait_for(lambda: not arm.playing, timeout=WAIT)
    assert np.max(np.abs(np.array(stop.points[-1].positions) - arm.state.q)) \
        <= planner.settings.goal_tolerance


def test_the_heartbeat_says_which_arm_is_planned_for(panda: Any) -> None:
    planner, client, _ = panda

    def arm() -> str:
        with client.lock:
            beats = [s for s in client.diagnostics if s.name.endswith(': planning')]
        values = [{kv.key: kv.value for kv in s.values} for s in beats]
        return next((v['arm'] for v in reversed(values) if v.get('state') == 'idle'
                     and 'arm' in v), '')
    assert wait_for(lambda: arm().startswith('serial arm panda'), timeout=WAIT), arm()
    assert 'panda_joint7' in arm() and "'panda_hand'" in arm() and 'building' not in arm()


def test_planning_joints_plans_a_subset_and_holds_the_others_at_joint_states(
        ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(**PANDA_PARAMETERS, planning_joints=JOINTS[:6])
    client = ros_graph.client()
    description = client.create_publisher(String, 'robot_description', LATCHED)
    client.publish(description, String(data=panda_urdf()))
    assert wait_for(lambda: planner.chain_arm is not None, timeout=MODEL_WAIT)
    assert planner.chain_arm.joint_names == tuple(JOINTS[:6])
    held = 0.3  # panda_joint7, held where joint_states has it
    states = client.create_publisher(JointState, 'joint_states', 10)
    client.publish(states, joint_state(JOINTS, READY[:6] + [held]))
    request = ComputeTrajectory.Request(use_current_state=True)
    request.goal_joints = joint_state(JOINTS[:6], GOAL[:6])
    response = client.compute(request, timeout=60.0)
    assert response.outcome.name == 'SUCCEEDED', response.outcome
    assert list(response.trajectory.joint_names) == JOINTS[:6]
    last = response.path.poses[-1].pose.position
    expected = reference_robot().tip_position(np.array(GOAL[:6] + [held]))
    np.testing.assert_allclose([last.x, last.y, last.z], expected, atol=1e-6)


def test_a_request_is_refused_while_the_model_is_built(ros_graph: RosGraph,
                                                       monkeypatch: pytest.MonkeyPatch) -> None:
    """The covering fit of a new mesh set takes minutes: requests are refused meanwhile."""
    from trajga_ros.ros.planner import chain_loader

    release = threading.Event()
    real = chain_loader.build_arm

    def slow(*args: Any, **kwargs: Any) -> Any:
        assert release.wait(MODEL_WAIT)
        return real(*args, **kwargs)
    monkeypatch.setattr(chain_loader, 'build_arm', slow)
    planner = ros_graph.planner(**PANDA_PARAMETERS)
    client = ros_graph.client()
    description = client.create_publisher(String, 'robot_description', LATCHED)
    client.publish(description, String(data=panda_urdf()))
    assert wait_for(lambda: 'building' in planner.arm_summary)
    states = client.create_publisher(JointState, 'joint_states', 10)
    client.publish(states, arm_state(client, READY))
    response = client.compute(joint_goal(ComputeTrajectory.Request, GOAL))
    assert response.outcome.name == 'INVALID_INPUT'
    assert 'is still being built' in response.outcome.reason
    release.set()
    assert wait_for(lambda: planner.chain_arm is not None, timeout=MODEL_WAIT)
    check_plan(client.compute(joint_goal(ComputeTrajectory.Request, GOAL), timeout=60.0), READY)
