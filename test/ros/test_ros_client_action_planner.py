"""
Tests of ``trajga request --plan-only`` / ``--execute`` against the real planner and fake arm.

The planner node and the fake arm run in this process (conftest's ``ros_graph``), the client as
the installed ``trajga`` executable, as a user runs it.
"""

from __future__ import annotations

import json
import signal
import subprocess
from typing import Any

import numpy as np
import pytest
from support.ros_graph import config_file, RosGraph
from support.waiting import wait_for
from test_ros_client_action import _read_terminal, PAPER, TRAJGA, trajga
from trajga_ros.ros.client.action_report import exit_status

pytestmark = pytest.mark.timeout(180)

#: The paper's obstacle; the fake arm starts at the paper's start (config/fake_arm.yaml).
OBSTACLE = ['--obstacle', '-0.2', '1.5']


def arm_positions(client: object) -> np.ndarray:
    state = wait_for(client.latest_state)
    assert state is not None, 'no joint_states from the fake arm'
    return np.array(state.position)


def test_plan_only_leaves_the_arm_still(ros_graph: RosGraph) -> None:
    ros_graph.planner(seed=1)
    ros_graph.fake_arm(time_scale=5.0)
    client = ros_graph.client()
    before = arm_positions(client)
    done = trajga('--plan-only', '--target', '-1.8', '0.2', *OBSTACLE, '--json')
    assert done.returncode == 0, done.stdout + done.stderr
    result = json.loads(done.stdout)
    assert result['success'] and result['name'] == 'SUCCEEDED' and result['reason'] == ''
    assert result['executed'] is False and result['execute'] is False
    assert result['request_id'] >= 1 and result['generations'] > 0
    assert result['cost_deg'] > 100.0 and result['plan_time_s'] > 0.0
    assert result['joint_names'] == ['joint1', 'joint2'] and len(result['trajectory']) > 10
    # From the arm's current state (use_current_state): the trajectory starts where it is.
    assert np.allclose(result['trajectory'][0]['positions'], before, atol=0.01)
    assert result['path'][0] == pytest.approx([1.7, 0.8], abs=1e-3)
    assert result['path'][-1] == pytest.approx([-1.8, 0.2], abs=1e-3)
    client.next_states(25)  # a trajectory sent before these states would have arrived
    assert not client.trajectories, 'plan only sent a trajectory'
    assert np.array_equal(arm_positions(client), before)


def test_execute_reaches_the_target_and_says_so(ros_graph: RosGraph) -> None:
    ros_graph.planner(seed=2)
    ros_graph.fake_arm(time_scale=5.0)
    client = ros_graph.client()
    arm_positions(client)
    done = trajga('--execute', '--target', '-1.8', '0.2', *OBSTACLE, '--json')
    assert done.returncode == 0, done.stdout + done.stderr
    result = json.loads(done.stdout)
    assert result['success'] and result['executed'] is True and result['status'] == 'SUCCEEDED'
    last = np.array(result['trajectory'][-1]['positions'])
    # The arm is where the trajectory ends, at rest (goal_tolerance 0.01 rad).
    assert np.max(np.abs(arm_positions(client) - last)) <= 0.01
    assert len(client.trajectories) == 1


def test_a_refused_trajectory_is_control_failed_not_success(ros_graph: RosGraph) -> None:
    ros_graph.planner(seed=3, execution_start_timeout=0.5)
    ros_graph.fake_arm(time_scale=5.0)  # start_tolerance 0.01 rad (config/fake_arm.yaml)
    client = ros_graph.client()
    before = arm_positions(client)
    # A start far from the arm's state: the fake arm refuses the trajectory, as MoveIt would
    # (and the target is not where the arm already is).
    done = trajga('--execute', '--start', '-1.8', '0.2', '--target', '1.0', '1.2', *OBSTACLE)
    assert done.returncode == 1, done.stdout + done.stderr
    lines = done.stdout.splitlines()
    assert lines[0].startswith('CONTROL_FAILED: '), done.stdout
    assert 'start' in lines[0] and '[request ' in lines[0]
    assert lines[1].startswith('  T = ') and lines[2] == '  executed: no'
    assert np.array_equal(arm_positions(client), before)


def test_ctrl_c_cancels_a_long_plan(ros_graph: RosGraph) -> None:
    # The paper's preset with a huge number of generations: planning lasts until canceled.
    ros_graph.planner(seed=4, preset='paper', generations=10_000_000, max_planning_time=120.0)
    ros_graph.fake_arm(time_scale=5.0)
    client = ros_graph.client()
    before = arm_positions(client)
    request = subprocess.Popen([TRAJGA, 'request', '--execute', '--target', '-1.8', '0.2',
                                *OBSTACLE], text=True, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
    try:
        def planning() -> bool:
            with client.lock:
                return any(kv.key == 'generation' and int(kv.value) > 10
                           for status in client.diagnostics for kv in status.values)
        assert wait_for(planning, 60.0), 'the planner never started planning'
        request.send_signal(signal.SIGINT)
        out, err = request.communicate(timeout=60.0)
    finally:
        if request.poll() is None:
            request.kill()
            request.wait()
    assert request.returncode == exit_status('CANCELED') == 1, out + err
    lines = out.splitlines()
    assert lines[0].startswith('CANCELED: canceled by the client'), out + err
    assert lines[-1] == '  canceled by this client: interrupted (Ctrl-C)'
    assert 'interrupted (Ctrl-C): canceling the goal' in err and 'Traceback' not in err
    assert not client.trajectories and np.array_equal(arm_positions(client), before)


def test_feedback_on_a_terminal_while_planning_and_executing(ros_graph: RosGraph) -> None:
    ros_graph.planner(seed=5)
    ros_graph.fake_arm(time_scale=1.0)  # a few seconds of execution: several feedbacks
    client = ros_graph.client()
    arm_positions(client)
    status, output = _read_terminal(['--execute', '--target', '-1.8', '0.2', *OBSTACLE])
    assert status == 0, output
    updates = [part.removesuffix('\x1b[K')
               for part in output.replace('\r\n', '\n').split('\r') if part]
    assert any(u.startswith('PLANNING  generation ') for u in updates), output
    progress = [u for u in updates if u.startswith('EXECUTING  progress ')]
    assert len(progress) >= 3, output
    assert updates[-1].startswith('\x1b[KSUCCEEDED [request ')
    assert '  executed: yes, the arm reached the last point' in updates[-1]


def test_a_planner_that_dies_mid_goal_ends_the_wait(ros_graph: RosGraph,
                                                    node_processes: Any) -> None:
    planner = node_processes('planner_node', '--ros-args', '--params-file',
                             config_file('planner.yaml'), '-p', 'preset:=paper',
                             '-p', 'generations:=10000000', '-p', 'max_planning_time:=120.0')
    client = ros_graph.client()
    request = subprocess.Popen([TRAJGA, 'request', '--plan-only', *PAPER, *OBSTACLE], text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               stdin=subprocess.DEVNULL)
    try:
        def planning() -> bool:
            with client.lock:
                return any(kv.key == 'generation' for status in client.diagnostics
                           for kv in status.values)
        assert wait_for(planning, 60.0), 'the planner never started planning'
        planner.process.kill()  # SIGKILL: no result, no goodbye
        planner.process.wait(10.0)
        out, err = request.communicate(timeout=60.0)
    finally:
        if request.poll() is None:
            request.kill()
            request.wait()
    assert request.returncode == 1, out + err
    assert 'trajga: error: the action server /plan_trajectory went away before the result' in err
    assert out == ''
