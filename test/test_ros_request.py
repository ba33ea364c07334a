"""Tests of ``trajga request`` and ``trajga demo``: the command-line ROS clients."""

from __future__ import annotations

import json
import os
from pathlib import Path
import subprocess
import sys

from conftest import RosGraph
import pytest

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
    assert 'trajga demo: plan: succeeded: T = ' in done.stdout
    assert 'arm reached the target' in done.stdout
    assert 'stopped planner_node (exit 0) and fake_arm_node (exit 0)' in done.stdout
