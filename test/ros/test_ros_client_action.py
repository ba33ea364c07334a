"""
Tests of ``trajga request --plan-only`` / ``--execute`` against a stand-in action server.

The server here follows docs/ros.md ("How to ask for a plan") with scripted answers: feedback while
"planning" and "executing", a typed result, a cancel that ends the goal CANCELED. The client
runs as the installed ``trajga`` executable, as a user runs it.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
import pty
import select
import signal
import subprocess
import sys
import threading
import time
from typing import Any

import numpy as np
import pytest
from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from support.ros_graph import RosGraph
from support.waiting import wait_for
from trajectory_msgs.msg import JointTrajectoryPoint
from trajga_interfaces.action import PlanTrajectory
from trajga_interfaces.msg import PlanOutcome
from trajga_ros.ros.client.action_report import exit_status
from trajga_ros.ros.messages import conversions

pytestmark = pytest.mark.timeout(120)

TRAJGA = str(Path(sys.executable).parent / 'trajga')
PAPER = ['--start', '1.7', '0.8', '--target', '-1.8', '0.2']


def trajga(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([TRAJGA, 'request', *args], capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL, env=os.environ.copy())


class StubPlanner(Node):
    """
    A ``plan_trajectory`` server with scripted behaviours, recording the goals it gets.

    ``behaviour``: ``succeed``, ``refuse`` (CONTROL_FAILED), ``lie`` (SUCCEEDED without
    executed), ``collide`` (GOAL_IN_COLLISION) or ``forever`` (plans until canceled, 60 s at
    most).
    """

    def __init__(self, context: Any, behaviour: str = 'succeed') -> None:
        super().__init__('trajga_planner', context=context)
        self.behaviour = behaviour
        self.goals: list[Any] = []
        self.cancels = 0
        self.feedbacks = 0
        self.requests = 0
        self.lock = threading.Lock()
        self.server = ActionServer(self, PlanTrajectory, 'plan_trajectory', self._execute,
                                   cancel_callback=self._cancel,
                                   callback_group=ReentrantCallbackGroup())

    def destroy_node(self) -> None:
        self.server.destroy()
        super().destroy_node()

    def _cancel(self, goal_handle: Any) -> CancelResponse:
        with self.lock:
            self.cancels += 1
        return CancelResponse.ACCEPT

    def _feedback(self, goal_handle: Any, state: str, generation: int, progress: float = 0.0,
                  best: float = math.inf) -> None:
        feedback = PlanTrajectory.Feedback(state=state, generation=generation,
                                           max_generations=500, best_cost=best,
                                           feasible=math.isfinite(best), elapsed=0.01 * generation,
                                           progress=progress)
        goal_handle.publish_feedback(feedback)
        with self.lock:
            self.feedbacks += 1

    def _result(self, name: str, reason: str = '', executed: bool = False,
                plan: bool = True) -> Any:
        with self.lock:
            self.requests += 1
        result = PlanTrajectory.Result()
        result.outcome = PlanOutcome(code=getattr(PlanOutcome, name), name=name, reason=reason)
        result.request_id = self.requests
        result.generations = 40
        result.planning_time = 0.25
        result.executed = executed
        if plan:
            result.cost = 1.9005
            result.trajectory.joint_names = ['joint1', 'joint2']
            for t in (0.0, 1.0, 2.5):
                point = JointTrajectoryPoint(positions=[t, -t], velocities=[0.0, 0.0],
                                             accelerations=[0.0, 0.0],
                                             time_from_start=conversions.duration_from_seconds(t))
                result.trajectory.points.append(point)
            result.path = conversions.ee_path_to_path(np.linspace([1.7, 0.8], [-1.8, 0.2], 5),
                                                      'base_link')
        else:
            result.cost = math.inf
        return result

    def _execute(self, goal_handle: Any) -> Any:
        goal = goal_handle.request
        with self.lock:
            self.goals.append(goal)
        if self.behaviour == 'forever':
            deadline = time.monotonic() + 60.0
            generation = 0
            while not goal_handle.is_cancel_requested and time.monotonic() < deadline:
                generation += 1
                self._feedback(goal_handle, 'PLANNING', generation)
                time.sleep(0.05)
            if goal_handle.is_cancel_requested:
                goal_handle.canceled()
                return self._result('CANCELED', 'canceled by the client', plan=False)
            goal_handle.abort()
            return self._result('TIMED_OUT', 'never canceled', plan=False)
        for generation in range(1, 21):
            self._feedback(goal_handle, 'PLANNING', generation,
                           best=2.0 - 0.001 * generation if generation > 5 else math.inf)
            time.sleep(0.03)
        if self.behaviour == 'collide':
            goal_handle.abort()
            return self._result('GOAL_IN_COLLISION', 'target (-1.800, 0.200): every '
                                'configuration touches an obstacle', plan=False)
        if goal.execute:
            for step in range(1, 11):
                self._feedback(goal_handle, 'EXECUTING', 20, progress=step / 10, best=1.9005)
                time.sleep(0.03)
        if self.behaviour == 'refuse':
            goal_handle.abort()
            return self._result('CONTROL_FAILED', 'the arm did not start moving within 2 s')
        goal_handle.succeed()
        return self._result('SUCCEEDED', executed=goal.execute and self.behaviour != 'lie')


def stub(ros_graph: RosGraph, behaviour: str = 'succeed') -> StubPlanner:
    return ros_graph.add(StubPlanner(ros_graph.context, behaviour))


# --- goals and results -----------------------------------------------------------------------

def test_plan_only_sends_the_goal_the_options_describe(ros_graph: RosGraph) -> None:
    server = stub(ros_graph)
    done = trajga('--plan-only', *PAPER, '--obstacle', '-0.2', '1.5', '--obstacle', '0', '0.5',
                  '--preset', 'paper', '--max-planning-time', '3', '--ignore-obstacles-topic',
                  '--json')
    assert done.returncode == 0, done.stdout + done.stderr
    goal = server.goals[-1]
    assert not goal.execute and not goal.use_current_state and goal.ignore_obstacles_topic
    assert not goal.replan
    assert (goal.goal.pose.position.x, goal.goal.pose.position.y) == (-1.8, 0.2)
    assert (goal.start.pose.position.x, goal.start.pose.position.y) == (1.7, 0.8)
    assert goal.goal.header.frame_id == goal.start.header.frame_id == 'base_link'
    assert [(p.x, p.y) for p in goal.obstacles] == [(-0.2, 1.5), (0.0, 0.5)]
    assert goal.preset == 'paper' and goal.max_planning_time == 3.0
    result = json.loads(done.stdout)  # one object, and nothing else on stdout
    assert result['service'] == 'plan_trajectory' and result['execute'] is False
    assert result['outcome'] == 'succeeded' and result['name'] == 'SUCCEEDED'
    assert result['code'] == 1 and result['success'] and result['status'] == 'SUCCEEDED'
    assert result['reason'] == '' and result['request_id'] == 1
    assert result['cost'] == pytest.approx(1.9005)
    assert result['cost_deg'] == pytest.approx(math.degrees(1.9005))
    assert result['plan_time_s'] == 0.25 and result['generations'] == 40
    assert result['executed'] is False and result['canceled_by_client'] == ''
    assert result['joint_names'] == ['joint1', 'joint2']
    assert [p['t'] for p in result['trajectory']] == [0.0, 1.0, 2.5]
    assert result['trajectory'][2]['positions'] == [2.5, -2.5]
    assert result['trajectory_duration_s'] == 2.5 and len(result['path']) == 5


def test_without_a_start_the_goal_uses_the_current_state(ros_graph: RosGraph) -> None:
    server = stub(ros_graph)
    done = trajga('--plan-only', '--target', '-1.8', '0.2')
    assert done.returncode == 0, done.stdout + done.stderr
    goal = server.goals[-1]
    assert goal.use_current_state and not goal.obstacles and not goal.ignore_obstacles_topic
    assert goal.preset == '' and goal.max_planning_time == 0.0
    assert done.stdout.splitlines() == [
        'SUCCEEDED [request 1]',
        '  T = 108.89 deg (1.9005 rad), planning 0.250 s, 40 generations',
        '  executed: no (plan only: a 2.50 s trajectory of 3 points, nothing sent to the arm)']
    assert '\r' not in done.stdout and 'PLANNING' not in done.stdout  # not a terminal


def test_a_scenario_gives_goal_obstacles(ros_graph: RosGraph) -> None:
    server = stub(ros_graph)
    scenario = str(Path(__file__).parents[2] / 'config' / 'scenarios'
                   / 'paper_one_obstacle_neg.yaml')
    done = trajga('--plan-only', '--scenario', scenario, '--from-current')
    assert done.returncode == 0, done.stdout + done.stderr
    goal = server.goals[-1]
    assert goal.use_current_state and [(p.x, p.y) for p in goal.obstacles] == [(-0.2, 1.5)]
    assert trajga('--plan-only', '--scenario', scenario, '--no-obstacles').returncode == 0
    assert not server.goals[-1].obstacles and server.goals[-1].ignore_obstacles_topic


@pytest.mark.parametrize('behaviour, status, head, executed', [
    ('succeed', 0, 'SUCCEEDED [request 1]', '  executed: yes, the arm reached the last point '
                                           'of the 2.50 s trajectory'),
    ('refuse', 1, 'CONTROL_FAILED: the arm did not start moving within 2 s [request 1]',
     '  executed: no'),
    ('lie', 1, "CONTROL_FAILED: the planner reported success but not that the arm reached the "
               "trajectory's last point (executed is false) [request 1]", '  executed: no'),
])
def test_execute_is_a_success_only_when_the_arm_executed(
        ros_graph: RosGraph, behaviour: str, status: int, head: str, executed: str) -> None:
    server = stub(ros_graph, behaviour)
    done = trajga('--execute', *PAPER)
    assert done.returncode == status, done.stdout + done.stderr
    assert server.goals[-1].execute and not server.goals[-1].replan
    lines = done.stdout.splitlines()
    assert lines[0] == head and lines[2] == executed
    as_json = json.loads(trajga('--execute', '--replan', *PAPER, '--json').stdout)
    assert server.goals[-1].execute and server.goals[-1].replan
    assert as_json['success'] is (status == 0) and as_json['execute'] is True
    assert as_json['name'] == ('SUCCEEDED' if status == 0 else 'CONTROL_FAILED')


def test_an_input_error_exits_2_with_its_reason(ros_graph: RosGraph) -> None:
    stub(ros_graph, 'collide')
    done = trajga('--plan-only', *PAPER, '--json')
    assert done.returncode == 2, done.stdout + done.stderr
    result = json.loads(done.stdout)
    assert result['name'] == 'GOAL_IN_COLLISION' and result['status'] == 'ABORTED'
    assert result['reason'].startswith('target (-1.800, 0.200): every configuration')
    assert result['cost'] is None and result['trajectory'] == [] and result['path'] == []


# --- Ctrl-C, feedback, no server, usage --------------------------------------------------------

def test_ctrl_c_cancels_the_goal_and_reports_canceled(ros_graph: RosGraph) -> None:
    server = stub(ros_graph, 'forever')
    client = subprocess.Popen([TRAJGA, 'request', '--execute', *PAPER], text=True,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              stdin=subprocess.DEVNULL)
    try:
        assert wait_for(lambda: server.feedbacks > 5, 30.0), 'the goal never started'
        client.send_signal(signal.SIGINT)
        out, err = client.communicate(timeout=30.0)
    finally:
        if client.poll() is None:
            client.kill()
            client.wait()
    assert client.returncode == exit_status('CANCELED') == 1, out + err
    assert server.cancels == 1
    assert out.splitlines()[0] == 'CANCELED: canceled by the client [request 1]'
    assert '  canceled by this client: interrupted (Ctrl-C)' in out.splitlines()
    assert 'interrupted (Ctrl-C): canceling the goal' in err and 'Traceback' not in err


def test_the_timeout_cancels_the_goal(ros_graph: RosGraph) -> None:
    server = stub(ros_graph, 'forever')
    done = trajga('--plan-only', *PAPER, '--timeout', '1', '--json')
    assert done.returncode == 1 and server.cancels == 1, done.stdout + done.stderr
    result = json.loads(done.stdout)
    assert result['name'] == 'CANCELED' and result['status'] == 'CANCELED'
    assert result['canceled_by_client'] == 'no result within --timeout 1 s'


def _read_terminal(args: list[str]) -> tuple[int, str]:
    """Run ``trajga request`` with stdout on a pseudo-terminal; return status and output."""
    master, slave = pty.openpty()
    process = subprocess.Popen([TRAJGA, 'request', *args], stdout=slave,
                               stderr=subprocess.PIPE, stdin=subprocess.DEVNULL)
    os.close(slave)
    chunks = []
    try:
        deadline = time.monotonic() + 60.0
        while time.monotonic() < deadline:
            ready, _, _ = select.select([master], [], [], 0.5)
            if ready:
                try:
                    data = os.read(master, 4096)
                except OSError:  # EIO: the other side is closed
                    break
                if not data:
                    break
                chunks.append(data)
            elif process.poll() is not None:
                break
        process.wait(30.0)
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        os.close(master)
    return process.returncode, b''.join(chunks).decode()


def test_feedback_is_one_updating_line_on_a_terminal(ros_graph: RosGraph) -> None:
    stub(ros_graph)
    status, output = _read_terminal(['--execute', *PAPER])
    assert status == 0, output
    # The terminal turns every newline into CR LF: only the lone CRs are the line's updates.
    updates = [part.removesuffix('\x1b[K')
               for part in output.replace('\r\n', '\n').split('\r') if part]
    planning = [u for u in updates if u.startswith('PLANNING')]
    executing = [u for u in updates if u.startswith('EXECUTING')]
    assert 'PLANNING  generation 1/500  no feasible path yet  0.01 s' in planning
    assert 'PLANNING  generation 20/500  best T 113.45 deg  0.20 s' in planning
    assert 'EXECUTING  progress 100%  0.20 s' in executing
    # The line is erased before the result, which then starts at the left margin.
    assert updates[-1].startswith('\x1b[KSUCCEEDED [request 1]')
    json_status, json_output = _read_terminal(['--execute', *PAPER, '--json'])
    assert json_status == 0 and '\r' not in json_output.replace('\r\n', '\n')
    assert json.loads(json_output)['executed'] is True


def test_without_a_server_it_fails_within_the_wait(ros_context: object) -> None:
    started = time.monotonic()
    done = trajga('--plan-only', '--target', '-1.8', '0.2', '--namespace', 'nobody')
    assert done.returncode == 2 and done.stdout == ''
    assert done.stderr.startswith('trajga: error: no plan_trajectory action server at '
                                  '/nobody/plan_trajectory after 5 s')
    assert 'ROS_DOMAIN_ID' in done.stderr
    assert time.monotonic() - started < 30.0  # liveness: bounded, not a measurement


@pytest.mark.parametrize('args, message', [
    (['--plan-only', '--execute', '--target', '0', '1'], 'not allowed with argument'),
    (['--latest', '--execute'], 'not allowed with argument'),
    (['--target', '0', '1', '--preset', 'paper'], '--preset needs --plan-only or --execute'),
    (['--target', '0', '1', '--ignore-obstacles-topic'], '--ignore-obstacles-topic needs'),
    (['--execute', '--target', '0', '1', '--preset', 'fast'], "invalid choice: 'fast'"),
    (['--plan-only', '--target', '0', '1', '--replan'], '--replan needs --execute'),
    (['--target', '0', '1', '--replan'], '--replan needs --execute'),
    (['--execute'], 'give a --target'),
])
def test_usage_errors_exit_2(args: list[str], message: str) -> None:
    done = trajga(*args)
    assert done.returncode == 2 and message in done.stderr and done.stdout == ''
