"""Tests of ``trajga request`` (ros.client.client) and ``trajga demo``: the ROS clients."""

from __future__ import annotations

import json
import os
from pathlib import Path
import subprocess
import sys
from typing import Any

from nav_msgs.srv import GetPlan
import numpy as np
import pytest
from rclpy.node import Node
from std_srvs.srv import Trigger
from support.ros_graph import RosGraph
from trajga_ros.ros.client.client import exit_status, format_result, PlannerClient, result_json
from trajga_ros.ros.messages import conversions

pytestmark = pytest.mark.timeout(90)

TRAJGA = str(Path(sys.executable).parent / 'trajga')


def trajga(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([TRAJGA, *args], capture_output=True, text=True, timeout=timeout,
                          stdin=subprocess.DEVNULL, env=os.environ.copy())


def test_request_plans_and_reports_like_trajga_plan(ros_graph: RosGraph) -> None:
    ros_graph.planner(seed=1, generations=30)
    done = trajga('request', '--obstacle', '-0.2', '1.5', '--start', '1.7', '0.8', '--target',
                  '-1.8', '0.2', '--json')
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)
    assert result['success'] and result['outcome'] == 'succeeded'
    assert result['obstacles'] == '1' and result['seed'] == '1'
    assert result['cost_deg'] > 100.0 and len(result['path']) > 10
    assert result['path'][0] == pytest.approx([1.7, 0.8]) and result['reason'] == ''
    unreachable = trajga('request', '--start', '1.7', '0.8', '--target', '3', '0')
    assert unreachable.returncode == 2
    assert unreachable.stdout.startswith('goal_unreachable: target (3.000, 0.000)')
    blocked = trajga('request', '--obstacle', '-0.2', '1.5', '--obstacle', '0', '0.5',
                     '--start', '1.7', '0.8', '--target', '-1.8', '0.2', '--latest')
    assert blocked.returncode == 1, blocked.stdout + blocked.stderr
    assert blocked.stdout.startswith('no_valid_path: no collision-free path found')


def test_request_without_a_planner_fails_clearly(ros_context: object) -> None:
    done = trajga('request', '--target', '-1.8', '0.2', '--namespace', 'nobody', '--wait', '1')
    assert done.returncode == 2
    assert 'no service /nobody/plan' in done.stderr and 'ROS_DOMAIN_ID' in done.stderr
    assert done.stdout == ''
    usage = trajga('request')
    assert usage.returncode == 2 and '--target' in usage.stderr


def test_the_demo_executes_the_papers_case() -> None:
    done = trajga('demo', '--time-scale', '10', '--seed', '3', timeout=120.0)
    assert done.returncode == 0, done.stdout + done.stderr
    assert 'trajga demo: result: SUCCEEDED [request 1]' in done.stdout
    assert 'trajga demo: result: executed: yes, the arm reached the last point' in done.stdout
    assert 'arm reached the target' in done.stdout
    assert 'stopped planner_node (exit 0) and fake_arm_node (exit 0)' in done.stdout


# --- what the client knows when no plan_status arrives ----------------------------------------

class SilentPlanner(Node):
    """Serves plan and plan_latest like the planner, but never publishes a plan_status."""

    def __init__(self, context: Any, points: int) -> None:
        super().__init__('silent_planner', context=context)
        self.points = points
        self.create_service(GetPlan, 'plan', self._plan)
        self.create_service(Trigger, 'plan_latest', self._latest)

    def _plan(self, request: GetPlan.Request, response: GetPlan.Response) -> GetPlan.Response:
        response.plan = conversions.ee_path_to_path(
            np.linspace([1.7, 0.8], [-1.8, 0.2], self.points), 'base_link')
        return response

    def _latest(self, request: Trigger.Request, response: Trigger.Response
                ) -> Trigger.Response:
        response.success = True
        response.message = 'SUCCEEDED: cost 108.89 deg (1.9005 rad), 0.048 s [request 7]'
        return response


@pytest.mark.parametrize('points', [57, 0])
def test_without_a_plan_status_the_client_reports_only_the_services_answer(
        ros_graph: RosGraph, points: int) -> None:
    """Regression: it reported SUCCEEDED for any path, then crashed formatting its figures."""
    ros_graph.add(SilentPlanner(ros_graph.context, points))
    client = PlannerClient('test_request', wait=10.0, status_wait=0.3,
                           context=ros_graph.context)
    try:
        result = client.plan((-1.8, 0.2), (1.7, 0.8))
        latest = client.plan_latest()
    finally:
        client.destroy_node()
    assert result['outcome'] == 'unknown' and not result['success']
    assert not result['status_received'] and len(result['path']) == points
    answer = f'a path of {points} poses' if points else 'no path'
    assert result['reason'] == ('no plan_status received within 0.3 s; the service answered '
                                f'with {answer}')
    assert format_result(result).splitlines()[0] == f'unknown: {result["reason"]}'
    assert exit_status(result) == 1
    # plan_latest's answer names its outcome: that much is known, the figures are not.
    assert latest['outcome'] == 'succeeded' and latest['success'], latest
    assert latest['request'] == '7' and latest['cost_deg'] is None
    assert format_result(latest) == 'succeeded: no plan_status received, the figures are unknown'
    assert exit_status(latest) == 0


@pytest.mark.parametrize('outcome, status', [('SUCCEEDED', 0), ('NO_VALID_PATH', 1),
                                             ('GOAL_IN_COLLISION', 2), ('INTERNAL_ERROR', 3),
                                             ('', 1), ('SOMETHING_NEW', 1)])
def test_exit_status_follows_the_outcome(outcome: str, status: int) -> None:
    result = result_json('plan', {'outcome': outcome, 'reason': 'why'}, np.zeros((0, 2)))
    assert exit_status(result) == status
    format_result(result)  # never raises, whatever is missing
