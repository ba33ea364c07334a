"""
``python -m benchmarks.replanning``: reaction and replan times of replanning while the arm moves.

In one process (as the ROS tests): the planner node, the fake arm in real time (100 Hz joint
states) and a client, on this machine in a DDS domain of its own
(:func:`trajga_ros.ros.support.processes.isolate_ros_graph`: a ``ROS_DOMAIN_ID`` set by the caller
is kept). Each trial sends a ``plan_trajectory`` goal with
``execute`` and ``replan`` between the paper's start and target (alternately), among the
paper's obstacle; once the arm has gone a quarter of the way (joint 1), an obstacle is
published where the tip will be at two thirds of the plan. Measured per trial:

- **reaction**: the obstacles message received by the planner to the stop published (the
  planner's own clock, :attr:`ReplanEvent.reaction_s`), and, from outside, the client's
  publication to its receipt of the stop (DDS both ways included);
- **replan**: the planner's time for the plan from where the stop ends (``plan_time_s``) and
  its time parameterisation; the plan runs while the arm brakes (about half a second), so what
  the arm waits for is the time from the arm seen at rest to the new trajectory published
  (target: at most the plan's time plus 5 ms);
- **violations**: joint states after the obstacle appeared that the independent checker
  (``benchmarks/independent_check.py``) finds within the clearance (target 0).

Prints one line per trial and the medians; ``--json FILE`` writes the figures, ``--plot
FILE.png`` the world-space figure of the first trial (:mod:`trajga_ros.viz.replanning`).
"""

from __future__ import annotations

import argparse
import datetime
import json
import statistics
import sys
import threading
import time
from typing import Any

import numpy as np
from trajga_ros.ros.support.processes import isolate_ros_graph

START, TARGET, OBSTACLE = (1.7, 0.8), (-1.8, 0.2), (-0.2, 1.5)
CLEARANCE = 0.02


def _wait(predicate: Any, timeout: float = 30.0) -> Any:
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value or time.monotonic() > deadline:
            return value
        time.sleep(0.002)


class Graph:
    """The planner, the fake arm and a client node, spun in one executor thread."""

    def __init__(self, seed: int) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.parameter import Parameter
        from trajga_ros.io.paths import config_path
        from trajga_ros.ros.fake_arm.fake_arm_node import FakeArmNode
        from trajga_ros.ros.planner.planner_node import EXECUTOR_THREADS, PlannerNode
        from trajga_ros.ros.support.executor import ThreadedExecutor

        self.context = Context()
        rclpy.init(context=self.context, args=[
            '--ros-args', '--params-file', str(config_path('planner.yaml')),
            '--params-file', str(config_path('fake_arm.yaml'))])
        self.executor = ThreadedExecutor(EXECUTOR_THREADS, context=self.context)
        self.planner = PlannerNode(context=self.context, parameter_overrides=[
            Parameter('seed', value=seed), Parameter('max_planning_time', value=10.0)])
        self.arm = FakeArmNode(context=self.context,
                               parameter_overrides=[Parameter('publish_rate', value=100.0)])
        self.client = _client(self.context)
        for node in (self.planner, self.arm, self.client):
            self.executor.add_node(node)
        self.thread = threading.Thread(target=self.executor.spin, daemon=True)
        self.thread.start()

    def close(self) -> None:
        """Stop planning, the executor and the nodes."""
        import rclpy
        self.planner.stop_planning()
        self.executor.shutdown()
        self.thread.join(10.0)
        for node in (self.client, self.arm, self.planner):
            node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _client(context: Any) -> Any:
    from geometry_msgs.msg import PoseArray
    from rclpy.action import ActionClient
    from rclpy.node import Node
    from sensor_msgs.msg import JointState
    from trajectory_msgs.msg import JointTrajectory
    from trajga_interfaces.action import PlanTrajectory

    node = Node('replanning_benchmark', context=context)
    node.lock = threading.Lock()
    node.states, node.trajectories = [], []

    def on_state(msg: Any) -> None:
        with node.lock:
            node.states.append((time.monotonic(), np.array(msg.position)))

    def on_trajectory(msg: Any) -> None:
        with node.lock:
            node.trajectories.append((time.monotonic(), msg))

    node.create_subscription(JointState, 'joint_states', on_state, 100)
    node.create_subscription(JointTrajectory, 'joint_trajectory', on_trajectory, 10)
    node.obstacles = node.create_publisher(PoseArray, 'obstacles', 10)
    node.action = ActionClient(node, PlanTrajectory, 'plan_trajectory')
    return node


def trial(graph: Graph, target: tuple[float, float]) -> dict[str, Any]:
    """Run one goal with an obstacle published onto the rest of its path; return figures."""
    from trajga_interfaces.action import PlanTrajectory
    from trajga_ros.robot.two_link.kinematics import TwoLinkArm
    from trajga_ros.ros.messages import conversions

    from benchmarks.independent_check import path_violations

    arm, client = TwoLinkArm(), graph.client
    client.obstacles.publish(conversions.points_to_pose_array([OBSTACLE], 'base_link'))
    time.sleep(0.2)
    with client.lock:
        client.trajectories.clear()
    goal = PlanTrajectory.Goal(execute=True, replan=True, use_current_state=True)
    goal.goal = conversions.pose_stamped(target, 'base_link')
    events_before = len(graph.planner.replan_events)
    future = client.action.send_goal_async(goal)
    assert _wait(future.done), 'the goal was not answered'
    result_future = future.result().get_result_async()
    assert _wait(lambda: client.trajectories), 'no trajectory sent'
    plan = np.array([p.positions for p in client.trajectories[0][1].points])
    quarter = plan[0, 0] + 0.25 * (plan[-1, 0] - plan[0, 0])
    direction = np.sign(plan[-1, 0] - plan[0, 0])
    assert _wait(lambda: direction * (client.states[-1][1][0] - quarter) >= 0.0)
    new = tuple(arm.forward(plan[int(0.65 * len(plan))]))
    published = time.monotonic()
    client.obstacles.publish(conversions.points_to_pose_array([OBSTACLE, new], 'base_link'))
    assert _wait(result_future.done, 60.0), 'no result'
    result = result_future.result().result
    events = graph.planner.replan_events[events_before:]
    with client.lock:
        states = np.array([q for t, q in client.states if t >= published])
        stop_seen = client.trajectories[1][0] if len(client.trajectories) > 1 else None
    close, crossings = path_violations(states, arm.link_lengths, [OBSTACLE, new], CLEARANCE)
    event = events[0] if events else None
    return {
        'outcome': result.outcome.name, 'reason': result.outcome.reason,
        'replans': int(result.replans), 'along': None if event is None else event.along,
        'executed': bool(result.executed),
        'reaction_ms': None if event is None else 1000 * event.reaction_s,
        'reaction_outside_ms': None if stop_seen is None else 1000 * (stop_seen - published),
        'replan_plan_ms': None if event is None or event.replan_time_s is None
        else 1000 * event.replan_time_s,
        'replan_timing_ms': None if event is None or event.replan_timing_s is None
        else 1000 * event.replan_timing_s,
        'replan_wall_ms': None if event is None or event.replan_wall_s is None
        else 1000 * event.replan_wall_s,
        'violations': close + crossings,
        'figure': {'original': plan.tolist(), 'obstacle': list(new),
                   'stop': None if event is None else event.stop.tolist(),
                   'new': [list(p.positions) for p in result.trajectory.points],
                   'executed': states.tolist()},
    }


def check_timing(counts: tuple[int, ...] = (1, 10, 100), repeats: int = 50) -> dict[str, float]:
    """
    Time the check of the rest of a path (from 30 % on) and the stop, without a graph.

    :return: median milliseconds per check for each number of obstacles (random, near the
        arm), and of planning a stop.
    """
    from trajga_ros.control.replan_curve import check_remainder, ControllerCurve
    from trajga_ros.ga import PRESETS
    from trajga_ros.planning import plan, PlanningProblem
    from trajga_ros.robot.two_link.collision import Scene
    from trajga_ros.robot.two_link.kinematics import TwoLinkArm
    from trajga_ros.ros.execution.replan_stop import plan_stop

    arm = TwoLinkArm()
    problem = PlanningProblem(arm=arm, scene=Scene(np.array([OBSTACLE]), CLEARANCE),
                              start=np.array(START), target=np.array(TARGET))
    result = plan(problem, PRESETS['default'].with_overrides(seed=1))
    curve = ControllerCurve.build(result.trajectory, arm.link_lengths)
    k = int(0.3 * len(curve))
    rng = np.random.default_rng(0)
    figures = {}

    def timed(run: Any) -> float:
        run()
        times = []
        for _ in range(repeats):
            started = time.perf_counter()
            run()
            times.append(time.perf_counter() - started)
        return 1000 * statistics.median(times)

    for count in counts:
        # Far from the path (the common case: nothing blocks, every interval is certified).
        angle = rng.uniform(np.pi, 2 * np.pi, count)
        scene = Scene(np.stack([1.5 * np.cos(angle), 1.5 * np.sin(angle)], axis=1), CLEARANCE)
        figures[f'check_{count}_obstacles_ms'] = timed(
            lambda: check_remainder(curve, k, curve.q[k], scene))
    scene = Scene(np.array([OBSTACLE]), CLEARANCE)
    figures['stop_ms'] = timed(lambda: plan_stop(curve, k, 0.0, curve.q[k], curve.qd[k],
                                                 problem.max_acceleration, scene, 0.05))
    figures['curve_samples'] = len(curve)
    return figures


def median(values: list[float | None]) -> float:
    """Median of the values measured (NaN when none)."""
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else float('nan')


def main(argv: list[str] | None = None) -> int:
    """Run the trials and print the figures; exit status 1 on a violation or a failed goal."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--trials', type=int, default=20)
    parser.add_argument('--seed', type=int, default=1)
    parser.add_argument('--json', default='', help='write the figures to this file')
    parser.add_argument('--plot', default='', help="write the first trial's figure (PNG)")
    args = parser.parse_args(argv)
    isolate_ros_graph()
    checks = check_timing()
    print('check of the rest of the path (median ms): ' + ', '.join(
        f'{k} {v:.2f}' for k, v in checks.items()), flush=True)
    graph = Graph(args.seed)
    rows = []
    try:
        assert _wait(lambda: graph.client.states), 'no joint_states from the fake arm'
        assert graph.client.action.wait_for_server(timeout_sec=10.0)
        for i in range(args.trials):
            row = trial(graph, TARGET if i % 2 == 0 else START)
            rows.append(row)
            shown = {k: '-' if v is None else f'{v:.1f}' for k, v in row.items()
                     if k.endswith('_ms')}
            print(f"trial {i + 1:2d}: {row['outcome']:<14} replans {row['replans']} reaction "
                  f"{shown['reaction_ms']} ms (outside {shown['reaction_outside_ms']} ms), "
                  f"replan {shown['replan_plan_ms']} ms planning + "
                  f"{shown['replan_timing_ms']} ms timing, {shown['replan_wall_ms']} ms "
                  f"rest to sent, stop along the path {row['along']}, violations "
                  f"{row['violations']} {row['reason']}", flush=True)
    finally:
        graph.close()
    summary = {
        'date': datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC'),
        'trials': len(rows), 'succeeded': sum(r['outcome'] == 'SUCCEEDED' for r in rows),
        'reaction_ms_median': median([r['reaction_ms'] for r in rows]),
        'reaction_outside_ms_median': median([r['reaction_outside_ms'] for r in rows]),
        'replan_plan_ms_median': median([r['replan_plan_ms'] for r in rows]),
        'replan_timing_ms_median': median([r['replan_timing_ms'] for r in rows]),
        'replan_wall_ms_median': median([r['replan_wall_ms'] for r in rows]),
        'violations': sum(r['violations'] for r in rows),
        **checks,
    }
    print(json.dumps(summary, indent=1))
    if args.json:
        with open(args.json, 'w', encoding='utf-8') as out:
            json.dump({'summary': summary, 'trials': rows}, out)
    if args.plot and rows:
        from trajga_ros.viz.replanning import write_replanning_figure
        first = rows[0]['figure']
        write_replanning_figure(args.plot, first, [OBSTACLE], CLEARANCE)
        print(f'figure: {args.plot}')
    return 0 if summary['violations'] == 0 and summary['succeeded'] == len(rows) else 1


if __name__ == '__main__':
    sys.exit(main())
