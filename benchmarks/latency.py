"""
``python -m benchmarks.latency``: what a plan costs around the plan itself.

Two figures, each a median (the machine's noise: say when it was measured, and compare ratios
from one run):

- **start-up**: the wall time of a fresh ``trajga plan SCENARIO`` process (the console script
  beside this interpreter), ``--cli-runs`` times; the first run is shown apart (it may compile
  the kernels, when numba's cache is cold). Target (issue 11): at most 1.5 s with a warm cache.
- **service latency**: a planner node in this process (its own executor in a thread, the
  parameters of ``config/planner.yaml`` with the scenario's clearance, ``mu`` and
  ``interior_points``) answers ``--requests`` GetPlan calls of a client node from the scenario's
  start to its target among its obstacles. For each, from the request's arrival (the node starts
  reading it, :meth:`RequestPath.prepare`) to the trajectory's publication on
  ``joint_trajectory`` (``publish`` returned), minus the plan's own ``plan_time_s``. Target: at
  most 5 ms. Shown in parts: arrival to the worker's start (reading and checks, then the
  hand-off to the worker thread), the plan
  call beyond ``plan_time_s`` (time parameterisation included, also shown alone), the plan's end
  to the publication (conversion and sending); and, seen by the client, the call's round trip
  minus ``plan_time_s`` (DDS included), and how long the publishers' calls take (the caller's
  answer waits for the status and the markers too).

The node's graph stays on this machine (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, a
``ROS_DOMAIN_ID`` of its own unless the caller set one). Exit status 0; 1 when a request failed.
"""

from __future__ import annotations

import argparse
from pathlib import Path
import statistics
import subprocess
import sys
import threading
import time
from typing import Any

from trajga_ros.io.paths import config_path
from trajga_ros.ros.support.processes import isolate_ros_graph

#: The figures' targets (s), issue 11.
STARTUP_TARGET = 1.5
LATENCY_TARGET = 0.005


def startup_times(scenario: str, runs: int) -> list[float]:
    """Run ``trajga plan SCENARIO`` ``runs`` times, each a fresh process; return the times (s)."""
    script = Path(sys.executable).with_name('trajga')
    command = [str(script)] if script.exists() else [
        sys.executable, '-c', 'import sys; from trajga_ros.cli.main import main; '
        'sys.exit(main())']
    times = []
    for _ in range(runs):
        started = time.perf_counter()
        subprocess.run(command + ['plan', scenario], stdout=subprocess.DEVNULL, check=False)
        times.append(time.perf_counter() - started)
    return times


class Recorder:
    """The instants (``time.perf_counter``, s) of each request, filled by the wrappers."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.arrived: list[float] = []
        self.prepared: list[float] = []
        self.plan_started: list[float] = []
        self.plan_ended: list[float] = []
        self.plan_time: list[float] = []
        self.timing_time: list[float] = []
        self.published: list[float] = []
        self.durations: dict[str, list[float]] = {}

    def stamp(self, name: str, value: float | None = None) -> None:
        """Append ``value`` (default: now) to the list ``name``."""
        with self.lock:
            getattr(self, name).append(time.perf_counter() if value is None else value)

    def timed(self, name: str, function: Any) -> Any:
        """Wrap ``function`` to record how long each call takes under ``name``."""
        def call(*args: Any, **kwargs: Any) -> Any:
            started = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                with self.lock:
                    self.durations.setdefault(name, []).append(time.perf_counter() - started)
        return call


def instrument(node: Any, recorder: Recorder) -> None:
    """Wrap the node's request reading and its trajectory publisher to stamp the instants."""
    path = node._path  # noqa: SLF001 - a benchmark's probe
    prepare = path.prepare

    def timed_prepare(*args: Any, **kwargs: Any) -> Any:
        recorder.stamp('arrived')
        try:
            return prepare(*args, **kwargs)
        finally:
            recorder.stamp('prepared')

    path.prepare = timed_prepare
    publisher = path.outputs._trajectory  # noqa: SLF001
    publish = publisher.publish

    def timed_publish(msg: Any) -> None:
        publish(msg)
        recorder.stamp('published')

    publisher.publish = timed_publish
    outputs = path.outputs
    for name in ('publish_plan', 'publish_result', 'publish_markers'):
        setattr(outputs, name, recorder.timed(name, getattr(outputs, name)))


def recording_plan(recorder: Recorder) -> Any:
    """Return the planner wrapped to stamp its start, end and own times."""
    from trajga_ros.planning import plan

    def timed(*args: Any, **kwargs: Any) -> Any:
        recorder.stamp('plan_started')
        result = plan(*args, **kwargs)
        recorder.stamp('plan_ended')
        recorder.stamp('plan_time', result.plan_time_s)
        recorder.stamp('timing_time', result.timing_time_s)
        return result
    return timed


def service_latency(scenario_file: str, requests: int) -> tuple[Recorder, list[float], int]:
    """
    Plan the scenario ``requests + 1`` times through a planner node (the first is not counted).

    :return: the recorder, the client's round trips (s) and the number of failed requests.
    """
    isolate_ros_graph()
    from geometry_msgs.msg import PoseArray
    from nav_msgs.srv import GetPlan
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from trajga_ros.io.scenario import load_scenario
    from trajga_ros.planning import warm
    from trajga_ros.ros.messages import conversions
    from trajga_ros.ros.planner.planner_node import EXECUTOR_THREADS, PlannerNode
    from trajga_ros.ros.support.executor import ThreadedExecutor

    warm.warm_up(lambda line: print(line, file=sys.stderr))
    scenario = load_scenario(scenario_file)
    problem = scenario.problem
    recorder = Recorder()
    context = Context()
    rclpy.init(context=context, args=['--ros-args', '--params-file',
                                      str(config_path('planner.yaml'))])
    executor = ThreadedExecutor(EXECUTOR_THREADS, context=context)
    nodes: list[Any] = []
    thread = threading.Thread(target=executor.spin, daemon=True)
    try:
        overrides = [Parameter('clearance', value=float(problem.scene.clearance)),
                     Parameter('mu', value=float(problem.mu)),
                     Parameter('interior_points', value=int(problem.interior_points))]
        planner = PlannerNode(plan_function=recording_plan(recorder), context=context,
                              parameter_overrides=overrides)
        nodes.append(planner)
        instrument(planner, recorder)
        client = Node('latency_client', context=context)
        nodes.append(client)
        for node in nodes:
            executor.add_node(node)
        thread.start()
        obstacles = client.create_publisher(PoseArray, 'obstacles', 10)
        plan_client = client.create_client(GetPlan, 'plan')
        if not plan_client.wait_for_service(timeout_sec=10.0):
            raise RuntimeError('no plan service after 10 s')
        deadline = time.monotonic() + 10.0
        while obstacles.get_subscription_count() < 1 and time.monotonic() < deadline:
            time.sleep(0.05)
        obstacles.publish(conversions.points_to_pose_array(
            problem.scene.obstacles, 'base_link', client.get_clock().now().to_msg()))
        time.sleep(0.3)
        round_trips, failed = [], 0
        for number in range(requests + 1):
            request = GetPlan.Request()
            request.goal = conversions.pose_stamped(problem.target, 'base_link',
                                                    client.get_clock().now().to_msg())
            request.start = conversions.pose_stamped(problem.start, 'base_link')
            started = time.perf_counter()
            future = plan_client.call_async(request)
            done = threading.Event()
            future.add_done_callback(lambda _: done.set())
            done.wait(60.0)
            elapsed = time.perf_counter() - started
            response = future.result() if future.done() else None
            if response is None or not response.plan.poses:
                failed += 1
            if number > 0:
                round_trips.append(elapsed)
            time.sleep(0.05)  # let the worker finish its report
    finally:
        for node in nodes:
            if hasattr(node, 'stop_planning'):
                node.stop_planning()
        executor.shutdown()
        thread.join(10.0)
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    return recorder, round_trips, failed


def _ms(values: list[float]) -> str:
    return f'{1e3 * statistics.median(values):7.2f} ms' if values else '    n/a'


def report_latency(recorder: Recorder, round_trips: list[float]) -> float:
    """Print the service latency's parts (medians, the first request left out); return it."""
    count = min(len(recorder.arrived), len(recorder.published), len(recorder.plan_time))
    pick = slice(1, count)
    arrived, started = recorder.arrived[pick], recorder.plan_started[pick]
    ended, published = recorder.plan_ended[pick], recorder.published[pick]
    plan_time, timing = recorder.plan_time[pick], recorder.timing_time[pick]
    overhead = [p - a - t for a, p, t in zip(arrived, published, plan_time)]
    print(f'  requests counted             {len(overhead)}')
    print(f'  plan_time_s                  {_ms(plan_time)}')
    print(f'  latency - plan_time_s        {_ms(overhead)}   (target <= '
          f'{1e3 * LATENCY_TARGET:g} ms)')
    print(f'    arrival -> worker start    {_ms([s - a for a, s in zip(arrived, started)])}')
    prepared = recorder.prepared[pick]
    print(f'      of which reading         {_ms([p - a for a, p in zip(arrived, prepared)])}')
    beyond = [e - s - t for s, e, t in zip(started, ended, plan_time)]
    print(f'    plan call - plan_time_s    {_ms(beyond)}')
    print(f'      of which timing_time_s   {_ms(timing)}')
    print(f'    plan end -> published      {_ms([p - e for e, p in zip(ended, published)])}')
    print(f'  client round trip - plan     '
          f'{_ms([r - t for r, t in zip(round_trips, plan_time)])}   (DDS both ways included)')
    for name, durations in sorted(recorder.durations.items()):
        print(f'    {name + " (whole call)":<27}{_ms(durations[1:])}')
    return statistics.median(overhead) if overhead else float('nan')


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark (see the module docstring); return the exit status."""
    parser = argparse.ArgumentParser(prog='python -m benchmarks.latency', description=__doc__
                                     .split('\n\n')[0])
    parser.add_argument('--scenario', default=str(config_path(
        'scenarios/paper_one_obstacle_neg.yaml')), help='the scenario planned')
    parser.add_argument('--cli-runs', type=int, default=5, help='trajga plan processes (5)')
    parser.add_argument('--requests', type=int, default=20, help='GetPlan calls counted (20)')
    args = parser.parse_args(argv)
    print(f'latency benchmark, {time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}, '
          f'{Path(args.scenario).name}')
    if args.cli_runs > 0:
        times = startup_times(args.scenario, args.cli_runs)
        rest = times[1:] or times
        print(f'trajga plan, fresh process: first {times[0]:.2f} s, median of the next '
              f'{len(rest)} {statistics.median(rest):.2f} s (target <= {STARTUP_TARGET:g} s)')
    if args.requests <= 0:
        return 0
    recorder, round_trips, failed = service_latency(args.scenario, args.requests)
    print(f'planner node, GetPlan, {args.requests} requests ({failed} failed):')
    report_latency(recorder, round_trips)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
