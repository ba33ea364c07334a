"""
``python -m benchmarks.chain_latency``: a 7-joint arm's service latency above its plan time.

Issue 19's target: a Panda's ``compute_trajectory`` answered at most 5 ms after its plan time
(a 161-point trajectory). Measured through the node's public interface only: ``planner_node``
runs as a child process (:func:`benchmarks.panda_graph.start_panda_node`), the Panda's URDF and
SRDF go out on ``robot_description`` and ``robot_description_semantic``, and a client node calls
``compute_trajectory`` ``--requests`` times (after ``--warm-up`` calls not counted), one after
another, from the ready pose to a joint goal whose straight joint line is free (an easy plan), the
start given as ``start_joints``. For each answer: the client's round trip (call to the future's
completion, DDS both ways included) minus the response's ``planning_time``, the
``planning_time`` itself and the trajectory's point count. Printed: medians and p90.

The node's graph stays on this machine (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, a
``ROS_DOMAIN_ID`` of its own unless the caller set one). Exit status 0; 1 when a request failed
or the node was not ready. Where the time goes inside the node: :mod:`benchmarks.chain_profile`.
"""

from __future__ import annotations

import argparse
from collections import Counter
import dataclasses
from pathlib import Path
import sys
import tempfile
import time
from typing import Any, Callable

import numpy as np
from trajga_ros.ros.support.processes import isolate_ros_graph

from benchmarks.panda_graph import GOAL, joint_request, READY, start_panda_node

#: Issue 19's target: latency above the plan time (s).
LATENCY_TARGET = 0.005


@dataclasses.dataclass
class LatencyReport:
    """
    What :func:`measure_latency` measured (times in s).

    :ivar round_trips: the client's round trip of every counted request.
    :ivar planning_times: the responses' ``planning_time``.
    :ivar points: the trajectories' point counts.
    :ivar outcomes: the counted requests' outcome names.
    :ivar problems: what went wrong outside the requests (node not ready, died...).
    :ivar log: the node's log.
    """

    round_trips: list[float] = dataclasses.field(default_factory=list)
    planning_times: list[float] = dataclasses.field(default_factory=list)
    points: list[int] = dataclasses.field(default_factory=list)
    outcomes: list[str] = dataclasses.field(default_factory=list)
    problems: list[str] = dataclasses.field(default_factory=list)
    log: str = ''

    @property
    def overheads(self) -> np.ndarray:
        """Round trip minus planning_time of each answered request (s)."""
        return np.array(self.round_trips) - np.array(self.planning_times)

    def ok(self) -> bool:
        """Tell whether every request succeeded and nothing else went wrong."""
        return bool(self.outcomes) and not self.problems and \
            all(name == 'SUCCEEDED' for name in self.outcomes)

    def summary(self) -> str:
        """Describe the run: medians and p90 in ms, the point counts, the outcomes."""
        lines = [f'requests: {len(self.outcomes)}, outcomes: ' + ', '.join(
            f'{name} {count}' for name, count in Counter(self.outcomes).most_common())]
        if self.round_trips:
            for name, values in (('round trip - planning_time', self.overheads),
                                 ('planning_time', np.array(self.planning_times)),
                                 ('round trip', np.array(self.round_trips))):
                p50, p90 = np.percentile(1e3 * values, [50, 90])
                lines.append(f'  {name:<27} median {p50:7.2f} ms, p90 {p90:7.2f} ms, '
                             f'max {1e3 * values.max():7.2f} ms')
            lines.append(f'  target: round trip - planning_time <= {1e3 * LATENCY_TARGET:g} ms')
            counts = Counter(self.points)
            lines.append('  trajectory points: ' + ', '.join(
                f'{n} ({count}x)' for n, count in sorted(counts.items())))
        lines.extend(f'problem: {problem}' for problem in self.problems)
        return '\n'.join(lines)


def measure_latency(requests: int = 50, warm_up: int = 3, goal: Any = GOAL,
                    log_dir: Path | None = None,
                    progress: Callable[[str], None] | None = None) -> LatencyReport:
    """
    Start a Panda planner node, call ``compute_trajectory`` ``warm_up + requests`` times, stop.

    :param requests: the requests counted.
    :param warm_up: the requests before, not counted (the worker's first plan pays imports).
    :param goal: the joint goal (rad), from :data:`~benchmarks.panda_graph.READY`.
    :param log_dir: where the node's log goes (default: a temporary directory).
    :param progress: called with a line of text now and then.
    """
    isolate_ros_graph()
    from benchmarks.panda_graph import PandaGraph

    say = progress or (lambda text: None)
    report = LatencyReport()
    with tempfile.TemporaryDirectory(prefix='trajga_chain_latency_') as scratch:
        node = start_panda_node(Path(log_dir) if log_dir is not None else Path(scratch))
        say(f'planner_node pid {node.pid}')
        graph = None
        try:
            graph = PandaGraph()
            missing = graph.wait_ready(node.alive)
            if missing:
                report.problems.append(missing)
                return report
            say(f'ready: {graph.arm}')
            for number in range(warm_up + requests):
                response, round_trip = graph.compute(joint_request(goal, READY))
                if number < warm_up:
                    continue
                if response is None:
                    report.outcomes.append('NO_ANSWER')
                    continue
                report.outcomes.append(response.outcome.name)
                report.round_trips.append(round_trip)
                report.planning_times.append(response.planning_time)
                report.points.append(len(response.trajectory.points))
            if not node.alive():
                report.problems.append('the node process ended')
        finally:
            if graph is not None:
                graph.close()
            status = node.stop()
            if status not in (0, None):
                report.problems.append(f'planner_node exited with status {status}')
            report.log = node.output()
    return report


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark (see the module docstring); return the exit status."""
    parser = argparse.ArgumentParser(prog='python -m benchmarks.chain_latency',
                                     description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--requests', type=int, default=50, help='requests counted (50)')
    parser.add_argument('--warm-up', type=int, default=3, help='requests not counted (3)')
    args = parser.parse_args(argv)
    if args.requests < 1 or args.warm_up < 0:
        parser.error('--requests must be >= 1 and --warm-up >= 0')
    load = ' '.join(Path('/proc/loadavg').read_text().split()[:3])
    print(f'chain latency benchmark (Panda, compute_trajectory), '
          f'{time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}, load average {load}')
    report = measure_latency(args.requests, args.warm_up,
                             progress=lambda text: print(f'chain_latency: {text}',
                                                         file=sys.stderr, flush=True))
    print(report.summary())
    if not report.ok():
        print('\n'.join(report.log.splitlines()[-30:]), file=sys.stderr)
    return 0 if report.ok() else 1


if __name__ == '__main__':
    sys.exit(main())
