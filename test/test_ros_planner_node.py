"""Tests of the planner node in one process: parameters, QoS, requests and their outcomes."""

from __future__ import annotations

import math
import threading
import time
from typing import Any

from conftest import check_trajectory_is_acceptable, parameters, RosGraph, wait_for
from geometry_msgs.msg import PoseStamped
import numpy as np
from numpy.testing import assert_allclose
import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajga_ros.kinematics import TwoLinkArm
from trajga_ros.outcome import Outcome
from trajga_ros.planner import PlanResult
from trajga_ros.ros import conversions, planner_node
from trajga_ros.ros.parameters import PLANNER_PARAMETERS
from trajga_ros.ros.planner_node import ConfigurationError, PlannerNode, WATCHDOG_GRACE

pytestmark = pytest.mark.timeout(60)

START, TARGET, OBSTACLE = (1.7, 0.8), (-1.8, 0.2), (-0.2, 1.5)
#: Small GA settings: these tests are about the node, not the quality of the plan.
QUICK = {'seed': 1, 'generations': 30}
ARM = TwoLinkArm()


def test_every_parameter_is_declared_with_a_description(ros_graph: RosGraph) -> None:
    planner = ros_graph.planner()
    names = [spec.name for spec in PLANNER_PARAMETERS]
    for name, descriptor in zip(names, planner.describe_parameters(names)):
        assert descriptor.description, name
        if descriptor.type in (ParameterType.PARAMETER_DOUBLE, ParameterType.PARAMETER_INTEGER):
            assert descriptor.floating_point_range or descriptor.integer_range, name
    assert planner.get_parameter('clearance').value == 0.02  # from config/planner.yaml


def test_a_bad_parameter_change_is_refused_with_a_reason(ros_graph: RosGraph) -> None:
    planner = ros_graph.planner()
    client = ros_graph.client()
    parameters = AsyncParameterClient(client, 'trajga_planner')
    assert parameters.wait_for_services(timeout_sec=10.0)
    for bad, words in [(Parameter('clearance', value=-0.5), 'clearance'),
                       (Parameter('population_size', value=1), 'population_size'),
                       (Parameter('joint_names', value=['a', 'b', 'c']), 'joint_names'),
                       (Parameter('preset', value='fast'), 'preset'),
                       (Parameter('clearance', value='wide'), 'type')]:
        result = client.result(parameters.set_parameters([bad])).results[0]
        assert not result.successful, bad.name
        assert words in result.reason
    assert planner.get_parameter('clearance').value == 0.02
    result = client.result(parameters.set_parameters([Parameter('clearance', value=0.05)]))
    assert result.results[0].successful
    assert planner.settings.clearance == 0.05


def test_bad_parameters_at_start_up_are_refused(ros_context: object) -> None:
    for overrides in ([Parameter('clearance', value=-1.0)],
                      [Parameter('link_lengths', value=[1.0, math.nan])],
                      [Parameter('population_size', value=10), Parameter('elitism', value=10)],
                      [Parameter('clearance', value='wide')]):
        with pytest.raises(ConfigurationError):
            PlannerNode(context=ros_context, parameter_overrides=overrides)


def test_publishers_have_the_documented_qos(ros_graph: RosGraph) -> None:
    planner = ros_graph.planner()
    expected = {'/planned_path': DurabilityPolicy.TRANSIENT_LOCAL,
                '/plan_status': DurabilityPolicy.TRANSIENT_LOCAL,
                '/joint_trajectory': DurabilityPolicy.VOLATILE}
    for topic, durability in expected.items():
        [info] = planner.get_publishers_info_by_topic(topic)
        assert info.qos_profile.durability == durability, topic
        assert info.qos_profile.reliability == ReliabilityPolicy.RELIABLE, topic


def test_a_plan_from_a_start_pose_is_published_as_a_valid_trajectory(
        ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    client = ros_graph.client()
    client.set_obstacles([OBSTACLE])
    path, status = client.plan(TARGET, start=START)
    assert status['outcome'] == 'SUCCEEDED', status
    assert status['obstacles'] == '1' and status['start_source'] == 'request'
    points = conversions.path_to_points(path)
    assert path.header.frame_id == 'base_link'
    assert_allclose(points[0], START, atol=1e-9)
    assert_allclose(points[-1], TARGET, atol=1e-9)
    assert wait_for(lambda: client.trajectories)
    [trajectory] = client.trajectories
    check_trajectory_is_acceptable(trajectory, ARM.inverse(np.array(START)))
    assert_allclose(trajectory.points[-1].positions, ARM.inverse(np.array(TARGET)), atol=1e-9)
    assert float(status['cost_deg']) > 100.0
    # planned_path is latched, joint_trajectory is not: a late joiner gets only the path.
    late = ros_graph.client('late_joiner')
    assert wait_for(lambda: late.paths)
    assert_allclose(conversions.path_to_points(late.paths[-1]), points)
    time.sleep(0.3)
    assert not late.trajectories


def test_plan_from_the_arm_state_without_joint_states_is_refused(ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    client = ros_graph.client()
    path, status = client.plan(TARGET)
    assert not path.poses
    assert status['outcome'] == 'INVALID_INPUT'
    assert 'joint_states' in status['reason']


def test_a_joint_state_on_the_other_elbow_branch_is_refused(ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    client = ros_graph.client()
    publisher = client.create_publisher(JointState, 'joint_states', 10)
    client.publish(publisher, conversions.joint_state(['joint1', 'joint2'], [1.0, -0.5]))
    path, status = client.plan(TARGET)
    assert not path.poses
    assert status['outcome'] == 'START_UNREACHABLE', status
    assert 'elbow' in status['reason']


def test_plan_latest_plans_from_the_topics(ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    client = ros_graph.client()
    response = client.call(client.latest_client, Trigger.Request())
    assert not response.success
    assert response.message.startswith('INVALID_INPUT: no target')
    client.set_obstacles([OBSTACLE])
    client.publish(client.start_publisher, conversions.pose_stamped(START, 'base_link'))
    client.publish(client.target_publisher, conversions.pose_stamped(TARGET, ''))
    for _ in range(2):  # no arm: the start pose is used again
        response = client.call(client.latest_client, Trigger.Request())
        assert response.success, response.message
        assert response.message.startswith('SUCCEEDED: cost ')
        assert wait_for(lambda: client.statuses and client.statuses[-1].message
                        == response.message.rsplit(' [request', 1)[0])
        values = {kv.key: kv.value for kv in client.statuses[-1].values}
        assert values['start_source'] == 'start_pose' and values['obstacles'] == '1'


def test_equal_seeds_give_equal_plans(ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    client = ros_graph.client()
    client.set_obstacles([OBSTACLE])
    first_path, first = client.plan(TARGET, start=START)
    second_path, second = client.plan(TARGET, start=START)
    assert first['outcome'] == second['outcome'] == 'SUCCEEDED'
    assert first['seed'] == second['seed'] == '1'
    assert first['cost_rad'] == second['cost_rad']
    assert_allclose(conversions.path_to_points(first_path),
                    conversions.path_to_points(second_path))


def test_auto_plan_plans_when_a_target_arrives(ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(**QUICK)
    client = ros_graph.client()
    client.publish(client.start_publisher, conversions.pose_stamped(START, 'base_link'))
    client.publish(client.target_publisher, conversions.pose_stamped(TARGET, 'base_link'))
    time.sleep(0.3)
    assert not client.trajectories  # auto_plan is off
    assert planner.set_parameters([Parameter('auto_plan', value=True)])[0].successful
    client.publish(client.target_publisher, conversions.pose_stamped(TARGET, 'base_link'))
    assert wait_for(lambda: client.trajectories)
    assert wait_for(lambda: any({kv.key: kv.value for kv in s.values}.get('source')
                                == 'auto_plan' for s in client.statuses))


@pytest.mark.parametrize('overrides, outcome, words', [
    ({'generations': 5}, 'NO_VALID_PATH', 'no collision-free path found in 5 generations'),
    ({'generations': 10**8, 'max_planning_time': 0.3}, 'TIMED_OUT', 'max_planning_time 0.3 s'),
], ids=['no_valid_path', 'timed_out'])
def test_a_blocked_target_fails_with_the_search_outcome(ros_graph: RosGraph, overrides: dict,
                                                        outcome: str, words: str) -> None:
    """Link 1 must sweep theta1 = pi / 2, where it hits the obstacle (0, 0.5): no path."""
    ros_graph.planner(seed=1, **overrides)
    client = ros_graph.client()
    client.set_obstacles([OBSTACLE, (0.0, 0.5)])
    started = time.monotonic()
    path, status = client.plan(TARGET, start=START)
    assert not path.poses
    assert status['outcome'] == outcome, status
    assert words in status['reason']
    assert time.monotonic() - started < 5.0
    time.sleep(0.2)
    assert not client.trajectories  # only successes are published


def test_a_pose_in_another_frame_is_refused(ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    client = ros_graph.client()
    path, status = client.plan(TARGET, start=START, frame_id='map')
    assert not path.poses
    assert status['outcome'] == 'INVALID_INPUT'
    assert "frame 'map'" in status['reason'] and 'tf' in status['reason']
    client.set_obstacles([OBSTACLE], frame_id='odom')
    path, status = client.plan(TARGET, start=START)
    assert status['outcome'] == 'INVALID_INPUT' and 'obstacles' in status['reason']


def test_the_start_pose_is_used_until_a_plan_from_it_succeeds(ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    client = ros_graph.client()
    state = client.create_publisher(JointState, 'joint_states', 10)
    q_elsewhere = ARM.inverse(np.array([0.5, 1.5]))
    client.publish(state, conversions.joint_state(['joint1', 'joint2'], q_elsewhere))
    client.publish(client.start_publisher, conversions.pose_stamped(START, 'base_link'))
    client.publish(client.target_publisher, PoseStamped(pose=conversions.xy_to_pose(TARGET)))
    sources = []
    for _ in range(2):
        response = client.call(client.latest_client, Trigger.Request())
        assert response.success, response.message
        wait_for(lambda: len(client.statuses) > len(sources))
        values = {kv.key: kv.value for kv in client.statuses[-1].values}
        sources.append(values['start_source'])
    assert sources == ['start_pose', 'joint_states']


def ignores_its_budget(problem: object, config: object, should_stop: Any) -> PlanResult:
    """Plan like a GA that polls should_stop but never looks at the clock."""
    while not should_stop():
        time.sleep(0.001)
    return PlanResult(Outcome.PREEMPTED, generations=7)


def test_the_watchdog_stops_a_plan_that_overruns_its_budget(ros_graph: RosGraph) -> None:
    ros_graph.add(PlannerNode(context=ros_graph.context, plan_function=ignores_its_budget,
                              parameter_overrides=parameters(max_planning_time=0.3)))
    client = ros_graph.client()
    started = time.monotonic()
    path, status = client.plan(TARGET, start=START)
    assert 0.3 + WATCHDOG_GRACE <= time.monotonic() - started < 3.0
    assert not path.poses
    assert status['outcome'] == 'TIMED_OUT'
    assert 'max_planning_time 0.3 s' in status['reason'] and 'watchdog' in status['reason']


def test_a_caller_is_answered_even_when_the_planner_hangs(ros_graph: RosGraph,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    release = threading.Event()

    def hangs(problem: object, config: object, should_stop: Any) -> PlanResult:
        release.wait(10.0)  # ignores should_stop: stuck outside the GA loop
        return PlanResult(Outcome.SUCCEEDED, generations=1)

    monkeypatch.setattr(planner_node, 'ANSWER_GRACE', 0.5)
    planner = ros_graph.add(PlannerNode(context=ros_graph.context, plan_function=hangs,
                                        parameter_overrides=parameters(max_planning_time=0.2)))
    client = ros_graph.client()
    started = time.monotonic()
    path, status = client.plan(TARGET, start=START)
    assert time.monotonic() - started < 3.0
    assert not path.poses
    assert status['outcome'] == 'TIMED_OUT' and 'late result will be discarded' in status['reason']
    release.set()
    assert wait_for(lambda: not planner.planning)
    time.sleep(0.2)
    assert not client.trajectories  # the late success was discarded, not published
