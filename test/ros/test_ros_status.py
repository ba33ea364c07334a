"""Tests of ros.planner.status: the log line, plan_status and /diagnostics, without a graph."""

from __future__ import annotations

import math

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticStatus
import numpy as np
import pytest
from support.ros_results import fake_result
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import time_parameterise
from trajga_ros.planning import PlanResult
from trajga_ros.ros.planner import status
from trajga_ros.ros.requests.progress import Progress
from trajga_ros.ros.requests.request import Request
from trajga_ros.ros.support.parameters import defaults, PLANNER_PARAMETERS, PlannerSettings

SETTINGS = PlannerSettings.from_values(defaults(PLANNER_PARAMETERS))


def request(**fields: object) -> Request:
    values = {'number': 3, 'source': 'plan', 'settings': SETTINGS,
              'stamp': Time(sec=12, nanosec=345), 'start': np.array([1.7, 0.8]),
              'start_source': 'request', 'target': np.array([-1.8, 0.2]),
              'obstacles': np.array([[-0.2, 1.5]])}
    return Request(**{**values, **fields})


def success() -> PlanResult:
    q = np.array([[0.1, 0.7], [0.5, 0.8], [1.0, 0.9]])
    return fake_result(Outcome.SUCCEEDED, cost=math.radians(108.89), plan_time_s=0.048,
                      generations=48, evaluations=1536, seed=1, joint_path=q,
                      trajectory=time_parameterise(q, 1.0, 2.0))


@pytest.mark.parametrize('outcome, note, level', [
    (Outcome.SUCCEEDED, '', DiagnosticStatus.OK),
    (Outcome.SUCCEEDED, 'stopped early (time budget reached)', DiagnosticStatus.WARN),
    (Outcome.PREEMPTED, '', DiagnosticStatus.WARN),
    (Outcome.INTERNAL_ERROR, '', DiagnosticStatus.ERROR),
    *[(outcome, '', DiagnosticStatus.ERROR) for outcome in Outcome
      if outcome not in (Outcome.SUCCEEDED, Outcome.PREEMPTED)],
])
def test_the_level_of_a_final_status(outcome: Outcome, note: str, level: bytes) -> None:
    assert status.status_level(PlanResult(outcome, note=note)) == level


def test_the_progress_message() -> None:
    assert status.progress_message(Progress(37, math.radians(110.24), True, 0.414), 500) \
        == 'planning, generation 37/500, best T 110.2 deg, 0.41 s'
    assert status.progress_message(Progress(1, math.inf, False, 0.0), 500) \
        == 'planning, generation 1/500, no feasible path yet, 0.00 s'


def test_the_plan_status_of_a_success_carries_what_a_client_reads() -> None:
    result = success()
    msg = status.plan_status('trajga_planner', request(), result)
    assert msg.name == 'trajga_planner: plan' and msg.level == DiagnosticStatus.OK
    assert msg.message.startswith('SUCCEEDED: cost 108.89 deg (1.9005 rad), 0.048 s, '
                                  '48 generations, trajectory of ')
    values = {kv.key: kv.value for kv in msg.values}
    assert values['request'] == '3' and values['source'] == 'plan'
    assert values['request_stamp'] == '12.000000345'
    assert values['outcome'] == 'SUCCEEDED' and values['reason'] == ''
    assert values['cost_deg'] == '108.8900' and values['seed'] == '1'
    assert values['start'] == '(1.700, 0.800)' and values['target'] == '(-1.800, 0.200)'
    assert values['start_source'] == 'request' and values['obstacles'] == '1'
    assert values['trajectory_points'] == str(len(result.trajectory.t))
    done = status.done_values(msg, result)
    assert done['state'] == 'done' and done['feasible'] == 'true'
    assert done['cost_deg'] == values['cost_deg']


def test_a_request_refused_before_its_inputs_were_read_says_so() -> None:
    refused = request(stamp=None, start=None, start_source='', target=None, obstacles=None)
    result = PlanResult(Outcome.INVALID_INPUT, 'no target: nothing has been received')
    values = status.result_values(refused, result)
    assert values['request_stamp'] == '' and values['start'] == '?'
    assert values['obstacles'] == '?' and values['outcome'] == 'INVALID_INPUT'
    assert status.log_line(refused, result) == (
        'request 3 (plan): start ? from ?, target ?, ? obstacle(s) -> INVALID_INPUT: no '
        'target: nothing has been received [0.000 s, 0 generations]')


def test_the_log_line_of_a_success() -> None:
    line = status.log_line(request(start_source='joint_states'), success())
    assert line.startswith('request 3 (plan): start (1.700, 0.800) from joint_states, target '
                           '(-1.800, 0.200), 1 obstacle(s) -> SUCCEEDED: cost 108.89 deg')
    assert '[' not in line


def test_progress_values() -> None:
    values = status.progress_values(request(), Progress(5, math.radians(120.0), True, 0.25))
    assert values['state'] == 'planning' and values['generation'] == '5'
    assert values['max_generations'] == str(SETTINGS.ga.generations)
    assert values['best_cost_deg'] == '120.0000' and values['feasible'] == 'true'
    assert values['request_stamp'] == '12.000000345'


def test_status_names_carry_the_nodes_fully_qualified_name() -> None:
    assert status.status_name('/arm1/trajga_planner', status.PLANNING_TASK) \
        == '/arm1/trajga_planner: planning'
    assert status.status_name('/trajga_planner', status.PLAN_TASK) == '/trajga_planner: plan'
    msg = status.plan_status('/arm2/trajga_planner', request(), success())
    assert msg.name == '/arm2/trajga_planner: plan'


def test_the_heartbeat_says_idle_and_what_the_last_request_ended_with() -> None:
    assert status.heartbeat_message(None, '') == 'idle, no request yet'
    assert status.heartbeat_message(3, 'SUCCEEDED') == 'idle, last request 3: SUCCEEDED'
    assert status.heartbeat_values(None, '', 'parameters') == {
        'state': 'idle', 'last_request': '', 'last_outcome': '', 'geometry_source': 'parameters'}
    values = status.heartbeat_values(7, 'GOAL_IN_COLLISION', 'robot_description: joint1, ...')
    assert values['last_request'] == '7' and values['last_outcome'] == 'GOAL_IN_COLLISION'
    assert values['geometry_source'] == 'robot_description: joint1, ...'
    assert 'request' not in values  # a heartbeat is no request's status
