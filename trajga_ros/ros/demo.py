"""
``trajga demo`` (``make demo``): the planner and the fake arm as processes, one plan, executed.

It starts ``planner_node`` and ``fake_arm_node`` with ``--ros-args --params-file
config/planner.yaml`` (and ``fake_arm.yaml``), sends a scenario (by default the paper's
one-obstacle case), calls ``plan``, follows the arm's ``joint_states`` until it is within
1e-3 rad of the trajectory's last point, prints what happened and stops both nodes with SIGINT
(then SIGKILL if one hangs). Every step is bounded in time; the exit status is 0 only when the
arm reached the target and both nodes stopped cleanly. Like every process here it stays on
this machine (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``) in a DDS domain of its own (a
``ROS_DOMAIN_ID`` from its PID unless one is set), which the node processes inherit.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
import sys
import tempfile
import time
from typing import Any

import numpy as np
from trajga_ros.io.exit_codes import EXIT_BAD_INPUT, EXIT_NO_PATH, EXIT_SUCCEEDED
from trajga_ros.ros.processes import isolate_ros_graph, NodeProcess

#: The arm has arrived when every joint is this close (rad) to the trajectory's last point.
ARRIVAL_TOLERANCE = 1e-3


def _say(text: str) -> None:
    print(f'trajga demo: {text}', flush=True)


def run(args: argparse.Namespace) -> int:
    """
    Run the demo with parsed arguments (see :func:`trajga_ros.cli.main.build_parser`).

    :return: 0 when the arm reached the target and both nodes stopped cleanly, 2 for a bad
        scenario file, else 1 (:mod:`trajga_ros.io.exit_codes`).
    """
    isolate_ros_graph()
    from trajga_ros.io.paths import config_path
    from trajga_ros.io.scenario import load_scenario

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
    """Send the scenario, plan, follow the arm; tell whether it reached the target."""
    import rclpy
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory
    from trajga_ros.core.collision import link_distances
    from trajga_ros.ros import conversions
    from trajga_ros.ros.client import format_result, PlannerClient, PlannerUnavailable

    problem = scenario.problem
    rclpy.init(args=['trajga_demo'])
    client = None
    try:
        client = PlannerClient('trajga_demo',
                               wait=max(1.0, min(20.0, deadline - time.monotonic())))
        states: list[JointState] = []
        trajectories: list[JointTrajectory] = []
        client.create_subscription(JointState, 'joint_states', states.append, 10)
        client.create_subscription(JointTrajectory, 'joint_trajectory', trajectories.append, 10)

        def spin_until(condition: Any, limit: float) -> bool:
            end = min(deadline, time.monotonic() + limit)
            while not condition():
                if time.monotonic() > end or not all(node.alive() for node in nodes):
                    return False
                client.spin_once(0.05)
            return True

        if not spin_until(lambda: states, 20.0):
            _say('no joint_states from the fake arm (did a node fail to start?)')
            return False
        obstacles = problem.scene.obstacles
        _say(f'scenario {scenario.name}: start ({problem.start[0]:.3f}, {problem.start[1]:.3f})'
             f' -> target ({problem.target[0]:.3f}, {problem.target[1]:.3f}), '
             f'{len(obstacles)} obstacle(s)')
        client.publish_input('obstacles', conversions.points_to_pose_array(obstacles,
                                                                         'base_link'))
        result = client.plan(problem.target, problem.start, 'base_link',
                             timeout=max(1.0, deadline - time.monotonic()))
        for line in format_result(result).splitlines():
            _say(f'plan: {line.strip()}')
        if not result['success'] or not spin_until(lambda: trajectories, 5.0):
            return False
        final = np.array(trajectories[-1].points[-1].positions)
        duration = conversions.seconds_from_duration(trajectories[-1].points[-1].time_from_start)
        _say(f'the arm executes a {duration:.2f} s trajectory (time_scale {time_scale:g})')
        seen: list[np.ndarray] = []
        next_report = time.monotonic()

        def arrived() -> bool:
            nonlocal next_report
            q = np.array(states[-1].position)
            seen.append(q)
            if time.monotonic() >= next_report:
                next_report += 0.5
                xy = problem.arm.forward(q)
                _say(f'  joints {np.degrees(q).round(1).tolist()} deg, end-effector '
                     f'({xy[0]:.3f}, {xy[1]:.3f}) m')
            return bool(np.max(np.abs(q - final)) < ARRIVAL_TOLERANCE)

        if not spin_until(arrived, duration / time_scale + 15.0):
            _say(f'the arm did not reach {final.tolist()} rad in time')
            return False
        executed = np.array(seen)
        distance = float(link_distances(executed, problem.arm.link_lengths, obstacles).min()) \
            if len(obstacles) else float('inf')
        xy = problem.arm.forward(executed[-1])
        _say(f'arm reached the target: joints {np.degrees(executed[-1]).round(2).tolist()} deg '
             f'(within {ARRIVAL_TOLERANCE:g} rad), end-effector ({xy[0]:.4f}, {xy[1]:.4f}) m; '
             f'closest approach of a link to an obstacle {distance:.3f} m')
        return True
    except PlannerUnavailable as exc:
        _say(f'error: {exc}')
        return False
    finally:
        if client is not None:
            client.destroy_node()
        rclpy.try_shutdown()
