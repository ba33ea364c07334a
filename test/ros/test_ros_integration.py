"""
End-to-end tests of the ROS graph: the planner and the fake arm in one process and as processes.

The arm's executed motion is checked by an independent collision check written here from
scratch (forward kinematics and point-to-segment distances), and against the velocity limits.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
import time
from typing import Any, Callable

import numpy as np
import pytest
from rclpy.context import Context
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from std_srvs.srv import Trigger
from support.ros_graph import check_trajectory_is_acceptable, config_file, RosGraph, TestClient
from support.typed_goals import typed_request
from support.waiting import wait_for
from trajectory_msgs.msg import JointTrajectory
from trajga_interfaces.srv import ComputeTrajectory
from trajga_ros.control.playback import JointSample, Playback
from trajga_ros.io.paths import config_path
from trajga_ros.ros.messages import conversions

pytestmark = pytest.mark.timeout(90)

START, TARGET, OBSTACLE = (1.7, 0.8), (-1.8, 0.2), (-0.2, 1.5)
LINKS = (1.0, 1.0)
CLEARANCE = 0.02                     # config/planner.yaml
MAX_VELOCITY = np.array([1.0, 1.0])  # config/planner.yaml
TIME_SCALE = 10.0
#: The paper's target configuration (elbow down): where the arm must end.
Q_TARGET = np.array([2.5927864018317277, 0.8762980611683402])
#: Runs until preempted, or until its max_planning_time (no stagnation stop).
ENDLESS = {'seed': 1, 'generations': 10**8, 'stagnation_generations': 0}


# --- an independent check of the executed motion ---------------------------------------------

def segment_distance(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> float:
    """Distance (m) from point ``p`` to the segment ``a b``."""
    ab, ap = b - a, p - a
    s = min(max(float(np.dot(ap, ab) / np.dot(ab, ab)), 0.0), 1.0)
    return float(np.hypot(*(ap - s * ab)))


def clearance_of(q: np.ndarray, obstacles: list[tuple[float, float]]) -> float:
    """Smallest distance (m) between either link at joint angles ``q`` and any obstacle."""
    elbow = LINKS[0] * np.array([math.cos(q[0]), math.sin(q[0])])
    tip = elbow + LINKS[1] * np.array([math.cos(q[0] + q[1]), math.sin(q[0] + q[1])])
    return min(segment_distance(a, b, np.array(p)) for p in obstacles
               for a, b in ((np.zeros(2), elbow), (elbow, tip)))


def follow_to(client: TestClient, q_target: np.ndarray, since: int,
              timeout: float = 15.0) -> list[Any]:
    """Collect the arm's joint states from index ``since`` until it is at ``q_target``."""
    def arrived() -> bool:
        state = client.latest_state()
        return np.max(np.abs(np.array(state.position) - q_target)) < 1e-3
    assert wait_for(arrived, timeout), f'the arm stopped at {client.latest_state().position}'
    with client.lock:
        return [msg for _, msg in client.joint_states[since:]]


def check_motion(states: list[Any], obstacles: list[tuple[float, float]]) -> None:
    """
    Check every joint state: collision-free with the clearance, within the velocity limit.

    However many states a busy machine lets through (the first, at the start, and the last, at
    the target, are always there), each must hold; the motion between them is checked by
    :func:`check_commanded_motion`.
    """
    assert len(states) >= 2
    positions = np.array([s.position for s in states])
    assert np.max(np.abs(positions - positions[0])) > 1.0  # it did move
    distances = [clearance_of(q, obstacles) for q in positions]
    # The controller interpolates between waypoints certified at the clearance: it may cut a
    # corner by far less than a millimetre, but never reaches an obstacle.
    assert min(distances) > CLEARANCE - 1e-3, min(distances)
    velocities = np.array([s.velocity for s in states])
    assert np.all(np.abs(velocities) <= MAX_VELOCITY * 1.02)
    stamps = np.array([conversions.nanoseconds_from_time(s.header.stamp) for s in states]) * 1e-9
    # The positions' own rate of change, in trajectory time (time_scale plays it faster).
    rates = np.abs(np.diff(positions, axis=0)) / (np.diff(stamps)[:, None] * TIME_SCALE)
    assert np.all(rates <= MAX_VELOCITY * 1.05), rates.max(axis=0)


def check_commanded_motion(msg: JointTrajectory, q_before: np.ndarray,
                           obstacles: list[tuple[float, float]]) -> None:
    """Check the trajectory sent, as the controller plays it (every ms): clear of the obstacles."""
    trajectory = conversions.trajectory_from_msg(msg, ['joint1', 'joint2'])
    playback = Playback(trajectory, JointSample.at_rest(q_before))
    times = np.arange(0.0, trajectory.duration + 1e-3, 1e-3)
    distances = [clearance_of(playback.sample(t)[0].q, obstacles) for t in times]
    assert min(distances) > CLEARANCE - 1e-3, min(distances)
    np.testing.assert_allclose(playback.sample(trajectory.duration)[0].q, Q_TARGET, atol=1e-9)


def next_state(client: TestClient) -> Any:
    """Return the first joint state received after now (bounded by the wait)."""
    with client.lock:
        count = len(client.joint_states)
    assert wait_for(lambda: len(client.joint_states) > count), 'no joint state came'
    return client.latest_state()


def wait_until_the_planner_hears_the_arm(client: TestClient, timeout: float = 20.0) -> None:
    """
    Wait until the planner has a joint state (discovery between processes takes its time).

    A goal beyond the reach from the arm's state is refused START_STATE_STALE while the
    planner has no joint state, GOAL_UNREACHABLE (without planning) once it has one.
    """
    probe = typed_request(ComputeTrajectory.Request, (3.0, 0.0))
    assert wait_for(lambda: client.compute(probe).outcome.name == 'GOAL_UNREACHABLE', timeout)


def plan_and_execute(client: TestClient) -> tuple[dict[str, str], list[Any]]:
    assert wait_for(client.latest_state), 'no joint_states from the fake arm'
    wait_until_the_planner_hears_the_arm(client)
    client.set_obstacles([OBSTACLE])
    with client.lock:
        since = len(client.joint_states)
    q_now = np.array(client.latest_state().position)
    path, status = client.plan(TARGET)  # from the arm's current state
    assert status['outcome'] == 'SUCCEEDED', status
    assert status['start_source'] == 'joint_states' and status['obstacles'] == '1'
    points = conversions.path_to_points(path)
    np.testing.assert_allclose(points[0], START, atol=1e-6)
    np.testing.assert_allclose(points[-1], TARGET, atol=1e-9)
    assert wait_for(lambda: client.trajectories)
    check_trajectory_is_acceptable(client.trajectories[-1], q_now)
    check_commanded_motion(client.trajectories[-1], q_now, [OBSTACLE])
    states = follow_to(client, Q_TARGET, since)
    check_motion(states, [OBSTACLE])
    return status, states


# --- end to end ----------------------------------------------------------------------------

def test_in_one_process_the_arm_reaches_the_target_around_the_obstacle(
        ros_graph: RosGraph) -> None:
    ros_graph.planner(seed=2)
    arm = ros_graph.fake_arm(time_scale=TIME_SCALE, publish_rate=100.0)
    client = ros_graph.client()
    status, states = plan_and_execute(client)
    assert float(status['cost_deg']) < 125.0  # the paper's optimum is 108.4 deg
    assert arm.accepted_count == 1 and arm.rejected_count == 0
    np.testing.assert_allclose(next_state(client).position, Q_TARGET, atol=1e-9)  # holds


def test_as_processes_the_arm_reaches_the_target_around_the_obstacle(
        ros_graph: RosGraph, node_processes: Callable[..., Any]) -> None:
    planner = node_processes('planner_node', '--ros-args', '--params-file',
                             config_file('planner.yaml'), '-p', 'seed:=2')
    arm = node_processes('fake_arm_node', '--ros-args', '--params-file',
                         config_file('fake_arm.yaml'), '-p', f'time_scale:={TIME_SCALE}',
                         '-p', 'publish_rate:=100.0')
    client = ros_graph.client()
    plan_and_execute(client)
    # Both stop cleanly on Ctrl-C (SIGINT), with status 0.
    assert planner.stop() == 0, planner.output()
    assert arm.stop() == 0, arm.output()
    log = planner.output()
    assert re.search(r'request \d+ \(plan\): start \(1.700, 0.800\) from joint_states, target '
                     r'\(-1.800, 0.200\), 1 obstacle\(s\) -> SUCCEEDED: cost', log), log
    assert 'playing a trajectory' in arm.output()


def test_nodes_with_bad_parameters_refuse_to_start(node_processes: Callable[..., Any]) -> None:
    planner = node_processes('planner_node', '--ros-args', '--params-file',
                             config_file('planner.yaml'), '-p', 'mu:=1.5')
    arm = node_processes('fake_arm_node', '--ros-args', '--params-file',
                         config_file('fake_arm.yaml'), '-p', 'initial_positions:=[.nan, 0.0]')
    for process, words in ((planner, 'mu'), (arm, 'initial_positions')):
        assert process.process.wait(20) == 1, process.output()
        assert 'refusing to start' in process.output() and words in process.output()


# --- preemption and responsiveness -----------------------------------------------------------

def publish_the_papers_case(client: TestClient) -> None:
    client.set_obstacles([OBSTACLE])
    client.publish(client.start_publisher, conversions.pose_stamped(START, 'base_link'))
    client.publish(client.target_publisher, conversions.pose_stamped(TARGET, 'base_link'))


def test_a_second_request_preempts_a_long_plan(ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(max_planning_time=30.0, **ENDLESS)
    client = ros_graph.client()
    publish_the_papers_case(client)
    first = client.call_async(client.latest_client, Trigger.Request())
    assert wait_for(lambda: planner.planning)
    assert planner.set_parameters([Parameter('generations', value=40)])[0].successful
    second_request = client.plan_request(TARGET, start=START)
    second = client.call_async(client.plan_client, second_request)
    first_response = client.result(first, 20.0)  # a liveness bound: within a generation
    assert not first_response.success
    assert first_response.message.startswith('PREEMPTED: preempted by a newer request'), \
        first_response.message
    second_path = client.result(second, 20.0).plan
    status = client.status_for(second_request)
    assert status['outcome'] == 'SUCCEEDED' and len(second_path.poses) > 10
    assert wait_for(lambda: client.trajectories)
    assert len(client.trajectories) == 1  # only the second plan was published


def test_the_node_stays_responsive_during_a_long_plan(ros_graph: RosGraph) -> None:
    # An answer that waited for the plan would come after it: each comes while it still runs.
    planner = ros_graph.planner(max_planning_time=4.0, **ENDLESS)
    client = ros_graph.client()
    parameters = AsyncParameterClient(client, 'trajga_planner')
    assert parameters.wait_for_services(timeout_sec=10.0)
    publish_the_papers_case(client)
    started = time.monotonic()
    long_plan = client.call_async(client.latest_client, Trigger.Request())
    assert wait_for(lambda: planner.planning)
    # A parameter read answers while the plan runs.
    values = client.result(parameters.get_parameters(['max_planning_time']), 5.0).values
    assert not long_plan.done()
    assert values[0].double_value == 4.0
    # A refused request is answered while the plan runs, and leaves it alone.
    bad_request = client.plan_request((math.nan, 0.2), start=START)
    assert not client.call(client.plan_client, bad_request, 5.0).plan.poses
    assert not long_plan.done()
    assert client.status_for(bad_request)['outcome'] == 'INVALID_INPUT'
    assert planner.planning
    # The long plan ends at its budget (never before it); it had a collision-free path.
    response = client.result(long_plan, 30.0)
    assert time.monotonic() - started > 3.9
    assert response.success, response.message
    assert 'stopped early (time budget reached)' in response.message


# --- bad input over ROS ----------------------------------------------------------------------

def test_bad_requests_fail_with_a_reason_and_the_nodes_go_on(ros_graph: RosGraph) -> None:
    ros_graph.planner(seed=1, generations=40)
    arm = ros_graph.fake_arm(time_scale=TIME_SCALE, publish_rate=100.0)
    client = ros_graph.client()
    assert wait_for(client.latest_state)
    q_start = np.array(client.latest_state().position)
    client.set_obstacles([OBSTACLE])
    cases = [
        ((math.nan, 0.2), START, 'INVALID_INPUT', 'non-finite'),
        ((3.0, 0.0), START, 'GOAL_UNREACHABLE', 'outside the reachable annulus'),
        ((0.5, -1.0), START, 'GOAL_UNREACHABLE', 'outside the joint limits'),
        (TARGET, OBSTACLE, 'START_IN_COLLISION', 'clearance'),
    ]
    for goal, start, outcome, words in cases:
        path, status = client.plan(goal, start=start)
        assert not path.poses, goal
        assert status['outcome'] == outcome, status
        assert words in status['reason'], status['reason']
    client.set_obstacles([OBSTACLE, (TARGET[0], TARGET[1] + 0.01)])
    path, status = client.plan(TARGET)
    assert status['outcome'] == 'GOAL_IN_COLLISION' and 'clearance 0.020 m' in status['reason']
    client.publish(client.target_publisher, conversions.pose_stamped((0.0, math.inf), ''))
    response = client.call(client.latest_client, Trigger.Request())
    assert not response.success
    assert response.message.startswith('INVALID_INPUT: target_pose has a non-finite value')
    assert not client.trajectories  # no failure was published (sent before the answers)
    # A malformed trajectory reaches the arm: refused, the arm keeps its state.
    bad = JointTrajectory(joint_names=['joint1', 'wrist'])
    client.publish(client.trajectory_publisher, bad, subscribers=2)
    assert wait_for(lambda: arm.rejected_count == 1)
    assert 'unknown joint' in arm.last_rejection
    np.testing.assert_allclose(client.latest_state().position, q_start, atol=0.0)
    # Both go on serving the next good request.
    with client.lock:
        client.trajectories.clear()
    plan_and_execute(client)


# --- the package's files after an install ----------------------------------------------------

def test_a_colcon_style_install_finds_the_config_through_the_ament_index(
        tmp_path: Path) -> None:
    """Install like colcon (setup.py install) into a prefix; ament_index finds config/ there."""
    source, prefix = tmp_path / 'src', tmp_path / 'install'
    root = Path(__file__).resolve().parents[2]
    source.mkdir()
    for name in ('setup.py', 'setup.cfg', 'package.xml'):
        shutil.copy(root / name, source / name)
    for name in ('resource', 'config', 'trajga_ros'):
        shutil.copytree(root / name, source / name,
                        ignore=shutil.ignore_patterns('__pycache__'))
    subprocess.run([sys.executable, 'setup.py', '-q', 'install', '--prefix', str(prefix),
                    '--single-version-externally-managed', '--record', str(tmp_path / 'files')],
                   cwd=source, check=True, capture_output=True, timeout=120)
    share = prefix / 'share' / 'trajga_ros'
    for executable in ('planner_node', 'fake_arm_node'):
        assert (prefix / 'lib' / 'trajga_ros' / executable).is_file()  # for `ros2 run`
    env = {**os.environ, 'AMENT_PREFIX_PATH': str(prefix)}
    found = subprocess.run(
        [sys.executable, '-c', 'from ament_index_python.packages import '
         'get_package_share_directory as share; print(share("trajga_ros"))'],
        env=env, check=True, capture_output=True, text=True, timeout=60).stdout.strip()
    assert Path(found) == share
    assert (share / 'config' / 'planner.yaml').is_file()
    assert (share / 'config' / 'fake_arm.yaml').is_file()
    assert (share / 'config' / 'scenarios' / 'paper_one_obstacle_neg.yaml').is_file()
    # trajga_ros.io.paths.config_path asks the ament index first.
    located = subprocess.run(
        [sys.executable, '-c', 'from trajga_ros.io.paths import config_path; '
         'print(config_path("planner.yaml"))'],
        env=env, check=True, capture_output=True, text=True, timeout=60).stdout.strip()
    assert Path(located) == share / 'config' / 'planner.yaml'


def test_the_pip_venv_falls_back_to_the_checkout(ros_context: Context) -> None:
    """An editable pip install has no share/ files: config_path finds the checkout's."""
    for name in ('planner.yaml', 'fake_arm.yaml'):
        assert config_path(name).is_file()
    assert config_path('planner.yaml').parent.parent == Path(__file__).resolve().parents[2]
