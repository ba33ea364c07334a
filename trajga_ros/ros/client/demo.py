"""
``trajga demo`` (``make demo``): the planner and the fake arm as processes, one plan, executed.

It starts ``planner_node`` and ``fake_arm_node`` with ``--ros-args --params-file
config/planner.yaml`` (and ``fake_arm.yaml``), sends a scenario (by default the paper's
one-obstacle case) as one ``plan_trajectory`` goal with ``execute: true``, prints the feedback
twice a second (with the arm's joints while it moves) and the result, checks on the arm's own
``joint_states`` that it is within 1e-3 rad of the trajectory's last point, and stops both
nodes with SIGINT (then SIGKILL if one hangs). Every step is bounded in time; the exit status
is 0 only when the arm reached the target and both nodes stopped cleanly. Like every process
here it stays on this machine (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) in a DDS domain of
its own (a ``ROS_DOMAIN_ID`` from its PID unless one is set), which the node processes inherit.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import signal
import sys
import tempfile
import time
from typing import Any

import numpy as np
import rclpy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState
from trajga_ros.io.exit_codes import EXIT_BAD_INPUT, EXIT_NO_PATH, EXIT_SUCCEEDED
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario
from trajga_ros.robot.two_link.collision import link_distances
from trajga_ros.ros.client import action_client, action_report
from trajga_ros.ros.support.processes import isolate_ros_graph, NodeProcess

#: The arm has arrived when every joint is this close (rad) to the trajectory's last point.
ARRIVAL_TOLERANCE = 1e-3
#: Seconds the two-link demo may take by default, and a serial arm's (its model is built first).
TWO_LINK_TIMEOUT = 90.0
CHAIN_TIMEOUT = 300.0


def _say(text: str) -> None:
    print(f'trajga demo: {text}', flush=True)


def run(args: argparse.Namespace) -> int:
    """
    Run the demo with parsed arguments (see :func:`trajga_ros.cli.main.build_parser`).

    With ``--robot`` other than ``two_link``: :func:`trajga_ros.ros.client.chain_demo.run`.

    :return: 0 when the arm reached the target and both nodes stopped cleanly, 2 for a bad
        scenario file, else 1 (:mod:`trajga_ros.io.exit_codes`).
    """
    if getattr(args, 'robot', 'two_link') != 'two_link':
        from trajga_ros.ros.client import chain_demo  # a serial arm's demo
        if args.timeout is None:
            args.timeout = CHAIN_TIMEOUT
        return chain_demo.run(args)
    if getattr(args, 'record', None):
        print('trajga: error: --record needs --robot (a serial arm)', file=sys.stderr)
        return EXIT_BAD_INPUT
    if args.timeout is None:
        args.timeout = TWO_LINK_TIMEOUT
    isolate_ros_graph()

    scenario_file = args.scenario or config_path('scenarios', 'paper_one_obstacle_neg.yaml')
    try:
        scenario = load_scenario(scenario_file)
    except ValueError as exc:
        print(f'trajga: error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    deadline = time.monotonic() + args.timeout
    _say(f'ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]}, ROS_AUTOMATIC_DISCOVERY_RANGE='
         f'{os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"]}')
    with tempfile.TemporaryDirectory(prefix='trajga_demo_') as logs:
        planner_args = ['--ros-args', '--params-file', str(config_path('planner.yaml'))]
        if args.seed is not None:
            planner_args += ['-p', f'seed:={args.seed}']
        nodes = [NodeProcess('planner_node', planner_args, Path(logs)),
                 NodeProcess('fake_arm_node',
                             ['--ros-args', '--params-file', str(config_path('fake_arm.yaml')),
                              '-p', f'time_scale:={float(args.time_scale)}'], Path(logs))]
        _say(f'started planner_node (pid {nodes[0].process.pid}) and fake_arm_node '
             f'(pid {nodes[1].process.pid})')
        ok = False
        try:
            ok = _drive(scenario, nodes, deadline, args.time_scale)
        except KeyboardInterrupt:
            _say('interrupted')
        finally:
            statuses = [node.stop() for node in nodes]
            _say(f'stopped planner_node (exit {statuses[0]}) and fake_arm_node '
                 f'(exit {statuses[1]})')
            if not ok or any(statuses):
                for node in nodes:
                    print(f'--- {node.name} output ---\n{node.output()}', file=sys.stderr)
    succeeded = ok and not any(statuses)
    _say('succeeded' if succeeded else 'FAILED')
    return EXIT_SUCCEEDED if succeeded else EXIT_NO_PATH


def _drive(scenario: Any, nodes: list[NodeProcess], deadline: float,
           time_scale: float) -> bool:
    """Send the scenario as a plan_trajectory goal that executes; tell whether the arm arrived."""
    problem = scenario.problem
    # Ctrl-C cancels the goal (as in trajga request); rclpy's handlers would shut down first.
    interrupts = action_client.Interrupts()
    previous = signal.signal(signal.SIGINT, interrupts)
    rclpy.init(args=['trajga_demo'], signal_handler_options=SignalHandlerOptions.NO)
    client = None
    try:
        client = action_client.PlanTrajectoryClient(
            'trajga_demo', interrupts=interrupts,
            wait=max(1.0, min(20.0, deadline - time.monotonic())))
        states: list[JointState] = []
        client.create_subscription(JointState, 'joint_states', states.append, 10)
        end = min(deadline, time.monotonic() + 20.0)
        while not states and time.monotonic() < end and not interrupts.count \
                and all(node.alive() for node in nodes):
            client.spin_once(0.05)
        if interrupts.count:
            _say('interrupted')
            return False
        if not states:
            _say('no joint_states from the fake arm (did a node fail to start?)')
            return False
        obstacles = problem.scene.obstacles
        _say(f'scenario {scenario.name}: start ({problem.start[0]:.3f}, {problem.start[1]:.3f})'
             f' -> target ({problem.target[0]:.3f}, {problem.target[1]:.3f}), '
             f'{len(obstacles)} obstacle(s)')
        _say(f'goal sent to plan_trajectory (execute: true, time_scale {time_scale:g})')
        first = len(states)  # the states from here on are the execution's
        next_report = [time.monotonic()]

        def report(feedback: Any) -> None:
            if time.monotonic() < next_report[0]:
                return
            next_report[0] = time.monotonic() + 0.5
            line = action_report.describe_feedback(feedback)
            if feedback.state == 'EXECUTING' and states:
                q = np.array(states[-1].position)
                xy = problem.arm.forward(q)
                line += (f', joints {np.degrees(q).round(1).tolist()} deg, end-effector '
                         f'({xy[0]:.3f}, {xy[1]:.3f}) m')
            _say(f'  {line}')

        goal = action_client.build_goal(problem.target, problem.start, obstacles, execute=True,
                          ignore_obstacles_topic=True)
        answer = client.send(goal, timeout=max(1.0, deadline - time.monotonic()),
                             on_feedback=report)
        data = action_report.answer_json(answer)
        for line in action_report.format_answer(data).splitlines():
            _say(f'result: {line.strip()}')
        if not data['success'] or not data['trajectory'] or interrupts.count:
            return False
        # The planner says the arm arrived; check it here too, on the arm's own joint_states.
        final = np.array(data['trajectory'][-1]['positions'])
        end = time.monotonic() + 5.0
        while time.monotonic() < end and np.max(np.abs(states[-1].position - final)) \
                >= ARRIVAL_TOLERANCE:
            client.spin_once(0.05)
        q = np.array(states[-1].position)
        if np.max(np.abs(q - final)) >= ARRIVAL_TOLERANCE:
            _say(f'the arm is at {q.tolist()} rad, not within {ARRIVAL_TOLERANCE:g} rad of '
                 f'{final.tolist()}')
            return False
        executed = np.array([state.position for state in states[first:]])
        distance = float(link_distances(executed, problem.arm.link_lengths, obstacles).min()) \
            if len(obstacles) else float('inf')
        xy = problem.arm.forward(q)
        _say(f'arm reached the target: joints {np.degrees(q).round(2).tolist()} deg '
             f'(within {ARRIVAL_TOLERANCE:g} rad), end-effector ({xy[0]:.4f}, {xy[1]:.4f}) m; '
             f'closest approach of a link to an obstacle {distance:.3f} m')
        return True
    except action_client.ActionUnavailable as exc:
        _say(f'error: {exc}')
        return False
    finally:
        if client is not None:
            client.destroy_node()
        rclpy.try_shutdown()
        signal.signal(signal.SIGINT, previous)
