"""
``trajga demo --robot panda`` (``make demo ROBOT=panda``): a serial arm planned and executed.

The planner and a fake arm of the robot run as processes (the shipped parameter files, then the
scenario's values, :mod:`trajga_ros.ros.client.demo_setup`): the fake arm publishes the URDF on
``robot_description`` and this process the SRDF on ``robot_description_semantic``, as MoveIt's
move_group does. Once the planner's heartbeat says its model of the arm is ready, the scene's
solids go out as collision objects (acknowledged), then one ``plan_trajectory`` goal with the
scenario's target (``goal_joints``, or a ``tip_link`` pose), ``use_current_state`` and
``execute: true``. Every ``joint_states`` sample from the goal to the arm's arrival is kept;
with ``--record FILE`` they are written for ``python -m benchmarks.chain_check_cli SCENARIO
FILE``, the independent checker (Pinocchio and coal on the URDF's meshes), which ``make demo``
runs after it: the package itself does not import the benchmarks. Every wait is bounded by
``--timeout``; the exit status is 0 only when the arm arrived and both nodes stopped cleanly.
"""

from __future__ import annotations

import argparse
import json
import os
from pathlib import Path
import signal
import sys
import tempfile
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
import numpy as np
import rclpy
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from trajga_ros.io.chain_scenario import ChainScenario, load_any_scenario
from trajga_ros.io.exit_codes import EXIT_BAD_INPUT, EXIT_NO_PATH, EXIT_SUCCEEDED
from trajga_ros.io.paths import config_path
from trajga_ros.ros.client import action_client, action_report, demo_setup, scene_messages
from trajga_ros.ros.client.chain_inputs import ChainRequest
from trajga_ros.ros.client.scene_publisher import ScenePublisher, SceneUnavailable
from trajga_ros.ros.support.node_support import LATCHED_QOS
from trajga_ros.ros.support.processes import isolate_ros_graph, NodeProcess
import yaml

#: The arm has arrived when every joint is this close (rad or m) to the trajectory's end.
ARRIVAL_TOLERANCE = 1e-3


def _say(text: str) -> None:
    print(f'trajga demo: {text}', flush=True)


def run(args: argparse.Namespace) -> int:
    """
    Run the demo of a serial arm (``args.robot``; ``args.scenario`` overrides its scene).

    :return: 0 when the arm reached the target and both nodes stopped cleanly, 2 for a bad
        scenario file, else 1.
    """
    isolate_ros_graph()
    try:
        source = args.scenario or demo_setup.default_scenario(args.robot)
        scenario = load_any_scenario(source)
        if not isinstance(scenario, ChainScenario):
            raise ValueError(f'{source} is a two-link scenario: run it without --robot')
        arm_values = demo_setup.fake_arm_values(scenario, args.time_scale)
    except ValueError as exc:
        print(f'trajga: error: {exc}', file=sys.stderr)
        return EXIT_BAD_INPUT
    deadline = time.monotonic() + args.timeout
    _say(f'ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]}, ROS_AUTOMATIC_DISCOVERY_RANGE='
         f'{os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"]}')
    with tempfile.TemporaryDirectory(prefix='trajga_demo_') as logs:
        arm_file = Path(logs) / 'fake_arm.yaml'
        arm_file.write_text(yaml.safe_dump({'/**/fake_arm': {'ros__parameters': arm_values}}),
                            encoding='utf-8')
        planner_args = ['--ros-args', '--params-file', str(config_path('planner.yaml')),
                        *demo_setup.planner_overrides(scenario, args.seed)]
        nodes = [NodeProcess('planner_node', planner_args, Path(logs)),
                 NodeProcess('fake_arm_node', ['--ros-args', '--params-file',
                                               str(config_path('fake_arm.yaml')),
                                               '--params-file', str(arm_file)], Path(logs))]
        _say(f'started planner_node (pid {nodes[0].pid}) and fake_arm_node (pid {nodes[1].pid}) '
             f'for {scenario.name}')
        ok, statuses = False, [None, None]
        try:
            ok = _drive(scenario, str(source), nodes, deadline, args)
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


def _wait_for_model(client: Any, nodes: list[NodeProcess], deadline: float,
                    interrupts: Any) -> str:
    """Wait for a planner heartbeat that names a serial arm whose model is ready; return it."""
    arms: list[str] = []

    def heard(msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name.endswith('trajga_planner: planning'):
                values = {kv.key: kv.value for kv in status.values}
                if 'arm' in values:
                    arms.append(values['arm'])

    subscription = client.create_subscription(DiagnosticArray, '/diagnostics', heard, 10)
    try:
        while time.monotonic() < deadline and not interrupts.count \
                and all(node.alive() for node in nodes):
            if arms and arms[-1].startswith('serial arm') and 'building' not in arms[-1]:
                return arms[-1]
            client.spin_once(0.1)
    finally:
        client.destroy_subscription(subscription)
    raise SceneUnavailable(f'the planner did not report a ready serial arm (last heartbeat: '
                           f'{arms[-1] if arms else "none"})')


def _drive(scenario: ChainScenario, source: str, nodes: list[NodeProcess], deadline: float,
           args: argparse.Namespace) -> bool:
    """Publish the SRDF and the scene, send the goal, follow it; tell whether the arm arrived."""
    interrupts = action_client.Interrupts()
    previous = signal.signal(signal.SIGINT, interrupts)
    rclpy.init(args=['trajga_demo'], signal_handler_options=SignalHandlerOptions.NO)
    client = None
    try:
        client = action_client.PlanTrajectoryClient(
            'trajga_demo', interrupts=interrupts,
            wait=max(1.0, min(30.0, deadline - time.monotonic())))
        if scenario.robot.srdf is not None:
            semantic = client.create_publisher(String, 'robot_description_semantic',
                                               LATCHED_QOS)
            semantic.publish(String(data=Path(scenario.robot.srdf).read_text(encoding='utf-8')))
        states: list[JointState] = []
        client.create_subscription(JointState, 'joint_states', states.append, 100)
        _say('waiting for the planner to build its model of the arm (from the covering cache: '
             'seconds; the first time for a robot: minutes)')
        arm = _wait_for_model(client, nodes, deadline, interrupts)
        _say(f'planner ready: {arm}')
        scene = ScenePublisher(client, client.spin_once,
                               max(1.0, min(30.0, deadline - time.monotonic())))
        objects = scene_messages.collision_objects(scenario.obstacles, scenario.robot.base_link,
                                                   scenario.name)
        scene.publish_objects(objects)
        _say(f'scene {scenario.name}: {len(objects)} collision objects published on '
             f'collision_objects, {len(scenario.obstacles.points)} points in the goal')
        request = _goal_request(scenario)
        goal = action_client.build_goal(None, None, None, execute=True,
                                        frame_id=scenario.robot.base_link)
        scene_messages.apply_chain_goal(goal, request, demo_setup.planned_joints(scenario))
        first = len(states)
        next_report = [time.monotonic()]

        def report(feedback: Any) -> None:
            if time.monotonic() >= next_report[0]:
                next_report[0] = time.monotonic() + 0.5
                _say(f'  {action_report.describe_feedback(feedback)}')

        _say("goal sent to plan_trajectory (execute: true, from the arm's current state)")
        answer = client.send(goal, timeout=max(1.0, deadline - time.monotonic()),
                             on_feedback=report)
        data = action_report.answer_json(answer)
        for line in action_report.format_answer(data).splitlines():
            _say(f'result: {line.strip()}')
        if not data['success'] or not data['trajectory'] or interrupts.count:
            return False
        return _check_arrival(client, scenario, source, states, first, data, args.record)
    except (action_client.ActionUnavailable, SceneUnavailable) as exc:
        _say(f'error: {exc}')
        return False
    finally:
        if client is not None:
            client.destroy_node()
        rclpy.try_shutdown()
        signal.signal(signal.SIGINT, previous)


def _goal_request(scenario: ChainScenario) -> ChainRequest:
    """Return the scenario's target as a chain request (joints, or the tip's pose)."""
    if scenario.target_joints is not None:
        return ChainRequest(joints=np.asarray(scenario.target_joints, dtype=float),
                            joint_names=demo_setup.planned_joints(scenario),
                            obstacles=scenario.obstacles, frame_id=scenario.robot.base_link)
    pose = scenario.target_pose
    return ChainRequest(position=np.asarray(pose.position, dtype=float),
                        orientation=None if pose.orientation is None
                        else np.asarray(pose.orientation, dtype=float),
                        obstacles=scenario.obstacles, frame_id=scenario.robot.base_link)


def _check_arrival(client: Any, scenario: ChainScenario, source: str,
                   states: list[JointState], first: int, data: dict[str, Any],
                   record_file: str | None) -> bool:
    """Check on the arm's own joint_states that it arrived; write the record; say so."""
    names = data['joint_names']
    final = np.array(data['trajectory'][-1]['positions'])

    def where() -> np.ndarray:
        state = states[-1]
        index = {name: i for i, name in enumerate(state.name)}
        return np.array([state.position[index[name]] for name in names])

    end = time.monotonic() + 5.0
    while time.monotonic() < end and np.max(np.abs(where() - final)) >= ARRIVAL_TOLERANCE:
        client.spin_once(0.05)
    q = where()
    if np.max(np.abs(q - final)) >= ARRIVAL_TOLERANCE:
        _say(f'the arm is at {q.tolist()}, not within {ARRIVAL_TOLERANCE:g} of {final.tolist()}')
        return False
    executed = [(list(s.name), list(s.position)) for s in states[first:]]
    record = demo_setup.record(scenario, source, names, executed)
    moved = np.abs(np.diff(np.array(record['joint_path']), axis=0)).sum()
    _say(f'arm reached the target within {ARRIVAL_TOLERANCE:g} rad: '
         f'{np.round(q, 3).tolist()}; {len(executed)} joint_states samples over the motion '
         f'(joints travelled {moved:.3f} rad in all)')
    if record_file:
        Path(record_file).write_text(json.dumps(record), encoding='utf-8')
        _say(f'executed joint_states written to {record_file}: check them with python -m '
             f'benchmarks.chain_check_cli {source} {record_file}')
    return True
