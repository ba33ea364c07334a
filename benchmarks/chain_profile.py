"""
``python -m benchmarks.chain_profile``: where a Panda's ``compute_trajectory`` spends its time.

The diagnosis behind :mod:`benchmarks.chain_latency` (which measures through the public
interface only): here the planner node runs in this process, so that its stages can be timed
(wrappers around the node's methods: a probe, not a product) and profiled with cProfile in the
threads that run them. Stages of each request, medians of ``--requests`` (after ``--warm-up``):

- ``read``: :meth:`RequestPath.prepare` (the request read, its problem built);
- ``plan call - planning_time``: the worker's planner call beyond the result's ``plan_time_s``;
- ``report``: :meth:`RequestPath._on_plan_finished` (log line, ``plan_status``,
  ``/diagnostics``, markers), run by the worker before the waiting caller is woken;
- ``fill_result``: the response built (trajectory and tip path messages);
- ``callback``: the whole service callback, and the client's round trip.

With ``--cprofile`` then the cProfile of the service thread, the worker's planner call and its
report, top ``--top`` functions by cumulative time. Same graph rules as the latency benchmark.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import statistics
import sys
import threading
import time
from typing import Any, Callable

from trajga_ros.ros.support.processes import isolate_ros_graph

from benchmarks.panda_graph import GOAL, joint_request, PANDA_PARAMETERS, READY


class Probe:
    """Durations (s) by stage and one cProfile per part, filled by :meth:`wrap`."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.durations: dict[str, list[float]] = {}
        self.profiles: dict[str, cProfile.Profile] = {}
        self.profiling = False

    def wrap(self, name: str, function: Callable[..., Any], profile: bool = False) -> Any:
        """Return ``function`` timed under ``name`` (and profiled when ``profile``)."""
        def call(*args: Any, **kwargs: Any) -> Any:
            profiler = None
            if profile and self.profiling:
                with self.lock:
                    profiler = self.profiles.setdefault(name, cProfile.Profile())
                profiler.enable()
            started = time.perf_counter()
            try:
                return function(*args, **kwargs)
            finally:
                elapsed = time.perf_counter() - started
                if profiler is not None:
                    profiler.disable()
                with self.lock:
                    self.durations.setdefault(name, []).append(elapsed)
        return call

    def record(self, name: str, value: float) -> None:
        """Append ``value`` (s) to the durations of ``name``."""
        with self.lock:
            self.durations.setdefault(name, []).append(value)


def run(requests: int, warm_up: int, top: int, profile: bool) -> int:
    """Profile ``requests`` calls; print the stages and the profiles; return the exit status."""
    isolate_ros_graph()
    import rclpy
    from rclpy.context import Context
    from rclpy.parameter import Parameter
    from trajga_ros.io.paths import config_path
    from trajga_ros.ros.planner import request_path, typed_interface
    from trajga_ros.ros.planner.planner_node import EXECUTOR_THREADS, PlannerNode
    from trajga_ros.ros.support.executor import ThreadedExecutor

    from benchmarks.panda_graph import PandaGraph

    probe = Probe()
    # Class attributes patched before the node binds them (its service takes the bound method).
    compute = typed_interface.TypedInterface._compute
    typed_interface.TypedInterface._compute = probe.wrap('callback', compute, profile=True)
    typed_interface.fill_result = probe.wrap('fill_result', typed_interface.fill_result)
    request_path.RequestPath.prepare = probe.wrap('read', request_path.RequestPath.prepare)
    request_path.RequestPath._on_plan_finished = probe.wrap(
        'report', request_path.RequestPath._on_plan_finished, profile=True)
    context = Context()
    rclpy.init(context=context, args=['--ros-args', '--params-file',
                                      str(config_path('planner.yaml'))])
    executor = ThreadedExecutor(EXECUTOR_THREADS, context=context)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    node, graph, failed = None, None, 0
    try:
        node = PlannerNode(context=context, parameter_overrides=[
            Parameter(name, value=value) for name, value in PANDA_PARAMETERS.items()])
        worker = node._path.worker  # noqa: SLF001 - a probe
        planner = probe.wrap('plan call', worker._plan, profile=True)  # noqa: SLF001

        def plan(*args: Any, **kwargs: Any) -> Any:
            result = planner(*args, **kwargs)
            probe.record('planning_time', result.plan_time_s)
            return result
        worker._plan = plan  # noqa: SLF001
        executor.add_node(node)
        spinner.start()
        graph = PandaGraph()
        missing = graph.wait_ready(lambda: True)
        if missing:
            print(missing, file=sys.stderr)
            return 1
        round_trips = []
        for number in range(warm_up + requests):
            if number == warm_up:
                with probe.lock:
                    probe.durations.clear()
                probe.profiling = profile
            response, round_trip = graph.compute(joint_request(GOAL, READY))
            failed += response is None or response.outcome.name != 'SUCCEEDED'
            if number >= warm_up:
                round_trips.append(round_trip)
        probe.durations['round trip'] = round_trips
    finally:
        if graph is not None:
            graph.close()
        if node is not None:
            node.stop_planning()
        executor.shutdown()
        spinner.join(10.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    report(probe, top)
    return 1 if failed else 0


def report(probe: Probe, top: int) -> None:
    """Print the stages' medians (ms) and the profiles' top functions."""
    d = probe.durations
    beyond = [c - t for c, t in zip(d.get('plan call', []), d.get('planning_time', []))]
    rows = [('read (prepare)', d.get('read', [])), ('planning_time', d.get('planning_time', [])),
            ('plan call - planning_time', beyond), ('report (_on_plan_finished)',
                                                    d.get('report', [])),
            ('fill_result', d.get('fill_result', [])), ('service callback', d.get('callback', [])),
            ('client round trip', d.get('round trip', []))]
    for name, values in rows:
        if values:
            print(f'  {name:<28} median {1e3 * statistics.median(values):7.2f} ms '
                  f'({len(values)} calls)')
    for name, profiler in probe.profiles.items():
        out = io.StringIO()
        pstats.Stats(profiler, stream=out).sort_stats('cumulative').print_stats(top)
        print(f'--- cProfile: {name} ---')
        print('\n'.join(line for line in out.getvalue().splitlines()[6:] if line.strip()))


def main(argv: list[str] | None = None) -> int:
    """Run the profile (see the module docstring); return the exit status."""
    parser = argparse.ArgumentParser(prog='python -m benchmarks.chain_profile',
                                     description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--requests', type=int, default=20, help='requests profiled (20)')
    parser.add_argument('--warm-up', type=int, default=3, help='requests not counted (3)')
    parser.add_argument('--top', type=int, default=25, help='functions shown per profile (25)')
    parser.add_argument('--cprofile', action='store_true',
                        help='also profile (the stages then include cProfile overhead)')
    args = parser.parse_args(argv)
    load = ' '.join(open('/proc/loadavg').read().split()[:3])
    print(f'chain profile (Panda, compute_trajectory, node in this process), '
          f'{time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}, load average {load}')
    return run(args.requests, args.warm_up, args.top, args.cprofile)


if __name__ == '__main__':
    sys.exit(main())
