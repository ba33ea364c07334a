"""Tests of the planner node in one process: parameters, QoS, requests and their outcomes."""

from __future__ import annotations

from collections import Counter
import math
import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseArray, PoseStamped
import numpy as np
from numpy.testing import assert_allclose
import pytest
from rcl_interfaces.msg import ParameterType
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import Trigger
from support.ros_graph import (
    check_trajectory_is_acceptable,
    LATCHED,
    parameters,
    RosGraph,
    TestClient,
)
from support.ros_results import fake_result
from support.typed_goals import typed_request
from support.urdfs import other_arm_urdf
from support.waiting import quiet, wait_for
from trajga_interfaces.srv import ComputeTrajectory
from trajga_ros.core.outcome import Outcome
from trajga_ros.planning import plan, PlanResult
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.planner import planner_node, request_path
from trajga_ros.ros.planner.planner_node import PlannerNode, WATCHDOG_GRACE
from trajga_ros.ros.requests.progress import PROGRESS_PERIOD
from trajga_ros.ros.support.node_support import ConfigurationError
from trajga_ros.ros.support.parameters import PLANNER_PARAMETERS
from visualization_msgs.msg import Marker, MarkerArray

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
                '/planner_markers': DurabilityPolicy.TRANSIENT_LOCAL,
                '/joint_trajectory': DurabilityPolicy.VOLATILE,
                '/diagnostics': DurabilityPolicy.VOLATILE}
    for topic, durability in expected.items():
        [info] = planner.get_publishers_info_by_topic(topic)
        assert info.qos_profile.durability == durability, topic
        assert info.qos_profile.reliability == ReliabilityPolicy.RELIABLE, topic


def test_each_input_topic_has_one_subscription_any_publisher_matches(ros_graph: RosGraph) -> None:
    """A default and a latched publisher (and best effort on joint_states): no QoS warning."""
    planner = ros_graph.planner()
    node = ros_graph.add(Node('qos_publishers', context=ros_graph.context))
    topics = {'start_pose': (PoseStamped, ReliabilityPolicy.RELIABLE),
              'target_pose': (PoseStamped, ReliabilityPolicy.RELIABLE),
              'obstacles': (PoseArray, ReliabilityPolicy.RELIABLE),
              'joint_states': (JointState, ReliabilityPolicy.BEST_EFFORT)}
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    incompatible: list[str] = []
    publishers = []
    for topic, (msg_type, reliability) in topics.items():
        [info] = [i for i in planner.get_subscriptions_info_by_topic(f'/{topic}')
                  if i.node_name == 'trajga_planner']
        assert info.qos_profile.reliability == reliability, topic
        assert info.qos_profile.durability == DurabilityPolicy.VOLATILE, topic
        for qos in [10, LATCHED] + ([best_effort] if topic == 'joint_states' else []):
            events = PublisherEventCallbacks(
                incompatible_qos=lambda event, topic=topic: incompatible.append(topic))
            publishers.append(node.create_publisher(msg_type, topic, qos,
                                                    event_callbacks=events))
    for publisher in publishers:
        assert wait_for(lambda: publisher.get_subscription_count() == 1), publisher.topic_name
    quiet()  # an incompatible match is reported after discovery
    assert not incompatible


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
    quiet()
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
    quiet()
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
    path, status = client.plan(TARGET, start=START)
    assert not path.poses
    assert status['outcome'] == outcome, status
    assert words in status['reason']
    quiet()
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


def ignores_its_budget(problem: object, config: object, should_stop: Any,
                       **_: Any) -> PlanResult:
    """Plan like a GA that polls should_stop but never looks at the clock."""
    while not should_stop():
        time.sleep(0.001)
    return fake_result(Outcome.PREEMPTED, generations=7)


def test_the_watchdog_stops_a_plan_that_overruns_its_budget(ros_graph: RosGraph) -> None:
    ros_graph.add(PlannerNode(context=ros_graph.context, plan_function=ignores_its_budget,
                              parameter_overrides=parameters(max_planning_time=0.3)))
    client = ros_graph.client()
    started = time.monotonic()
    path, status = client.plan(TARGET, start=START)
    assert 0.3 + WATCHDOG_GRACE <= time.monotonic() - started < 5.0
    assert not path.poses
    assert status['outcome'] == 'TIMED_OUT'
    assert 'max_planning_time 0.3 s' in status['reason'] and 'watchdog' in status['reason']


def test_a_caller_is_answered_even_when_the_planner_hangs(ros_graph: RosGraph,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    release = threading.Event()

    def hangs(problem: object, config: object, should_stop: Any, **_: Any) -> PlanResult:
        release.wait(10.0)  # ignores should_stop: stuck outside the GA loop
        return fake_result(Outcome.SUCCEEDED, generations=1)

    monkeypatch.setattr(request_path, 'ANSWER_GRACE', 0.5)
    planner = ros_graph.add(PlannerNode(context=ros_graph.context, plan_function=hangs,
                                        parameter_overrides=parameters(max_planning_time=0.2)))
    client = ros_graph.client()
    started = time.monotonic()
    path, status = client.plan(TARGET, start=START)
    assert time.monotonic() - started < 5.0  # 0.2 + 0.5 s, not the 10 s release
    assert not path.poses
    assert status['outcome'] == 'TIMED_OUT' and 'late result will be discarded' in status['reason']
    release.set()
    assert wait_for(lambda: not planner.planning)
    quiet()
    assert not client.trajectories  # the late success was discarded, not published


def test_a_planner_that_raises_is_an_internal_error_and_the_node_goes_on(
        ros_graph: RosGraph) -> None:
    calls = []

    def fails_once(problem: object, config: object, should_stop: Any, **kwargs: Any
                   ) -> PlanResult:
        calls.append(1)
        if len(calls) == 1:
            raise ZeroDivisionError('division by zero in the core')
        return plan(problem, config, should_stop=should_stop, **kwargs)

    ros_graph.add(PlannerNode(context=ros_graph.context, plan_function=fails_once,
                              parameter_overrides=parameters(**QUICK)))
    client = ros_graph.client()
    client.set_obstacles([OBSTACLE])
    path, status = client.plan(TARGET, start=START)
    assert not path.poses
    assert status['outcome'] == 'INTERNAL_ERROR', status
    assert 'ZeroDivisionError: division by zero in the core' in status['reason']
    final = final_status(client, status['request'])
    assert final.level == DiagnosticStatus.ERROR
    assert final.message.startswith('INTERNAL_ERROR: the planner raised ZeroDivisionError')
    # The next request is served normally, by the same worker thread.
    path, status = client.plan(TARGET, start=START)
    assert status['outcome'] == 'SUCCEEDED', status
    assert len(calls) == 2 and path.poses
    assert wait_for(lambda: client.trajectories)


def test_an_exception_while_reading_a_request_is_an_internal_error(
        ros_graph: RosGraph, monkeypatch: pytest.MonkeyPatch) -> None:
    planner = ros_graph.planner(**QUICK)
    client = ros_graph.client()

    def broken(*args: Any) -> None:
        raise KeyError('start_source')

    monkeypatch.setattr(planner_node, 'read_get_plan', broken)
    path, status = client.plan(TARGET, start=START)
    assert status['outcome'] == 'INTERNAL_ERROR', status
    assert "reading the request raised KeyError: 'start_source'" in status['reason']
    monkeypatch.undo()
    _, status = client.plan(TARGET, start=START)
    assert status['outcome'] == 'SUCCEEDED', status
    assert not planner.planning


def test_a_plan_that_cannot_be_published_is_an_internal_error(
        ros_graph: RosGraph, monkeypatch: pytest.MonkeyPatch) -> None:
    ros_graph.planner(**QUICK)
    client = ros_graph.client()

    def broken(*args: Any, **kwargs: Any) -> None:
        raise OSError('the middleware is gone')

    monkeypatch.setattr(conversions, 'trajectory_to_msg', broken)
    path, status = client.plan(TARGET, start=START)
    assert not path.poses
    assert status['outcome'] == 'INTERNAL_ERROR', status
    assert 'publishing the plan raised OSError: the middleware is gone' in status['reason']
    quiet()
    assert not client.trajectories


# --- markers and diagnostics -------------------------------------------------------------------

PLANNING = '/trajga_planner: planning'


def values_of(status: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def diagnostics_of(client: TestClient, request: str) -> list[DiagnosticStatus]:
    """Return the /diagnostics statuses of one request, in the order they arrived."""
    with client.lock:
        statuses = list(client.diagnostics)
    return [s for s in statuses if s.name == PLANNING and values_of(s).get('request') == request]


def final_status(client: TestClient, request: str) -> DiagnosticStatus:
    def find() -> DiagnosticStatus | None:
        done = [s for s in diagnostics_of(client, request) if values_of(s)['state'] == 'done']
        return done[-1] if done else None
    status = wait_for(find)
    assert status is not None, f'no final status of request {request} on /diagnostics'
    return status


def latched_markers(ros_graph: RosGraph) -> MarkerArray:
    """Subscribe after the fact (transient_local) and return the one MarkerArray received."""
    late = ros_graph.client('late_joiner')
    assert wait_for(lambda: late.markers), 'planner_markers is not latched'
    quiet()
    [msg] = late.markers  # depth 1: the last plan only
    return msg


def namespace_counts(msg: MarkerArray) -> dict[str, int]:
    assert msg.markers[0].action == Marker.DELETEALL
    assert all(m.header.frame_id == 'base_link' for m in msg.markers)
    return dict(Counter(m.ns for m in msg.markers[1:]))


def test_a_plan_is_shown_by_latched_markers_and_its_progress_on_diagnostics(
        ros_graph: RosGraph) -> None:
    # The paper's GA (120 individuals, no early stop) with no end but its 1 s budget: several
    # throttle periods (compiled, 1500 generations take less than one); it has a path after
    # its first generation, so the plan succeeds, stopped by the budget.
    ros_graph.planner(seed=1, preset='paper', generations=10**7, max_planning_time=1.0)
    client = ros_graph.client()
    client.set_obstacles([OBSTACLE])
    path, status = client.plan(TARGET, start=START)
    assert status['outcome'] == 'SUCCEEDED', status
    request = status['request']
    final = final_status(client, request)
    *progress, last = diagnostics_of(client, request)
    assert last is final
    assert len(progress) >= 2
    generations = []
    for report in progress:
        values = values_of(report)
        assert report.level == DiagnosticStatus.OK and values['state'] == 'planning'
        assert report.hardware_id == '/trajga_planner'
        assert report.message.startswith(f'planning, generation {values["generation"]}/10000000, ')
        assert values['feasible'] in ('true', 'false')
        float(values['best_cost_deg']), float(values['elapsed_s'])
        generations.append(int(values['generation']))
    assert generations[0] == 1 and generations == sorted(set(generations))
    assert generations[-1] <= int(status['generations'])
    # Throttled: not one per generation.
    assert len(progress) <= float(status['plan_time_s']) / PROGRESS_PERIOD + 2
    last_values = values_of(progress[-1])
    assert last_values['feasible'] == 'true' and 'best T' in progress[-1].message
    final_values = values_of(final)
    # A success cut short by its budget is a warning: it says so in its note.
    assert final.level == DiagnosticStatus.WARN and final.hardware_id == '/trajga_planner'
    assert 'stopped early (time budget reached)' in status['note'], status
    assert final.message.startswith(f'SUCCEEDED: cost {float(status["cost_deg"]):.2f} deg')
    assert final_values['feasible'] == 'true' and final_values['outcome'] == 'SUCCEEDED'
    assert final_values['cost_deg'] == status['cost_deg']
    assert final_values['plan_time_s'] == status['plan_time_s']

    msg = latched_markers(ros_graph)
    assert namespace_counts(msg) == {'obstacles': 1, 'reach': 1, 'endpoints': 2,
                                     'interior_points': 2, 'path': 1, 'arm_start': 1,
                                     'arm_target': 1, 'status': 1}
    groups = {m.ns: m for m in msg.markers[1:]}
    assert groups['obstacles'].scale.x == pytest.approx(2 * 0.02)  # config/planner.yaml
    assert_allclose([[p.x, p.y] for p in groups['path'].points],
                    conversions.path_to_points(path))
    assert_allclose([[p.x, p.y] for p in groups['arm_target'].points][-1], TARGET, atol=1e-9)
    assert groups['status'].text.startswith(f'request {request}\nSUCCEEDED: cost ')


def test_a_failure_is_an_error_and_its_markers_replace_the_previous_path(
        ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    client = ros_graph.client()
    client.set_obstacles([OBSTACLE])
    _, first = client.plan(TARGET, start=START)
    assert first['outcome'] == 'SUCCEEDED', first
    client.set_obstacles([OBSTACLE, (0.0, 0.5)])  # link 1 cannot sweep theta1 = pi / 2
    _, status = client.plan(TARGET, start=START)
    assert status['outcome'] == 'NO_VALID_PATH', status
    final = final_status(client, status['request'])
    assert final.level == DiagnosticStatus.ERROR
    assert final.message == f'NO_VALID_PATH: {status["reason"]}'
    assert values_of(final)['feasible'] == 'false'
    assert values_of(final)['reason'] == status['reason']

    msg = latched_markers(ros_graph)
    assert namespace_counts(msg) == {'obstacles': 2, 'reach': 1, 'endpoints': 2,
                                     'arm_start': 1, 'arm_target': 1, 'status': 1}
    [text] = [m for m in msg.markers if m.ns == 'status']
    assert text.type == Marker.TEXT_VIEW_FACING
    assert text.text.startswith(f'request {status["request"]}\nNO_VALID_PATH: no collision-free')

    # A request refused by validation never reaches planning: an ERROR, the markers stay.
    assert wait_for(lambda: len(client.markers) == 2)
    _, refused = client.plan(TARGET, start=START, frame_id='map')
    assert refused['outcome'] == 'INVALID_INPUT'
    final = final_status(client, refused['request'])
    assert final.level == DiagnosticStatus.ERROR
    assert final.message.startswith("INVALID_INPUT: goal is in frame 'map'")
    quiet()
    assert len(client.markers) == 2


# --- the arm from robot_description -------------------------------------------------------------

def test_the_urdfs_arm_is_planned_with_after_parameter_changes_and_a_bad_urdf_keeps_it(
        ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(**QUICK)
    client = ros_graph.client()
    description = client.create_publisher(String, 'robot_description', LATCHED)
    near = compute_request((-0.3, 0.5))  # 0.58 m from the base
    assert client.compute(near).outcome.name == 'SUCCEEDED'
    client.publish(description, String(data=other_arm_urdf(1.5, 0.5)))
    assert wait_for(lambda: planner.settings.arm.link_lengths.tolist() == [1.5, 0.5])
    assert planner.settings.geometry_source.startswith('robot_description: ')
    # |L1 - L2| = 1 m: the new arm cannot reach that close to its base.
    response = client.compute(near)
    assert response.outcome.name == 'GOAL_UNREACHABLE', response.outcome
    assert planner.set_parameters([Parameter('clearance', value=0.03)])[0].successful
    assert planner.settings.clearance == 0.03
    assert planner.settings.arm.link_lengths.tolist() == [1.5, 0.5]  # still the URDF's
    client.publish(description, String(data='<robot name="nothing"/>'))  # taken on return
    assert planner.settings.arm.link_lengths.tolist() == [1.5, 0.5]  # refused: kept
    assert client.compute(near).outcome.name == 'GOAL_UNREACHABLE'


def compute_request(goal: Any) -> ComputeTrajectory.Request:
    return typed_request(ComputeTrajectory.Request, goal, start=START)
