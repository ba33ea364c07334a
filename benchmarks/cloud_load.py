"""
``python -m benchmarks.cloud_load``: a Panda node planning goals while a large cloud streams in.

Issue 19's target: a 300,000-point cloud refreshed at 10 Hz while goals are planned, every goal
answered, the plan time within 2 x that without the cloud, the node's memory stable over 200
goals. Through the node's public interface only: ``planner_node`` runs as a child process
(:func:`benchmarks.panda_graph.start_panda_node`); ``--baseline`` goals are planned through
``compute_trajectory`` without a cloud, then a publisher process
(:mod:`benchmarks.cloud_stream`) sends ``obstacle_cloud`` (sensor-data QoS, x, y, z float32,
``point_step`` 16) at ``--rate`` Hz, ``--points`` points of a wall, a floor and a table clear of
the arm's motions (3 mm noise, 5 % NaN; ``--variants`` noise samples in turn), and ``--goals``
goals are planned one after another, from the ready pose to seeded joint goals near one whose
straight joint line is free (the baseline's goals are the first of the same sequence).

Printed: every goal's outcome (answered by outcome, unanswered), the median and p90 of
``planning_time`` and of the round trip, without and with the cloud (and their ratio over the
goals planned both ways), the node's CPU time per phase (``/proc/<pid>/stat``), its VmRSS
(``/proc/<pid>/status``) idle, after the baseline, at the start, middle and end of the cloud's
goals and its trend, the clouds published and those delivered to a probe process subscribed as
the node is (best effort, depth 1: the node's own count is not public), and the obstacles the
node drew for the last goal on ``planner_markers`` (the cloud's boxes: it reached the node's
scene). ``--big-shm`` runs everything with a Fast DDS profile whose shared-memory segment holds
the cloud. Bounded: every call has its timeout, the children die with this process. Exit status
0 when every goal was answered (a goal the cloud's boxes reach is answered GOAL_IN_COLLISION).
"""

from __future__ import annotations

import argparse
from collections import Counter
import dataclasses
import os
from pathlib import Path
import sys
import tempfile
import time
from typing import Any, Callable

import numpy as np
from trajga_ros.ros.support.processes import isolate_ros_graph

from benchmarks.cloud_stream import Child
from benchmarks.load.report import process_status
from benchmarks.panda_graph import GOAL, joint_request, READY, start_panda_node

#: Half-width (rad) of the joint goals drawn around GOAL.
GOAL_SPREAD = 0.15
#: A Fast DDS profile whose shared-memory segment holds a 300,000-point cloud.
BIG_SHM_PROFILE = Path(__file__).with_name('fastdds_big_shm.xml')
#: Seconds the probe may take to see the first cloud (its start and discovery included).
PROBE_WAIT = 30.0


def process_cpu_s(pid: int) -> float:
    """Return a process's CPU time so far (user + system, s) from ``/proc/<pid>/stat``."""
    fields = Path(f'/proc/{pid}/stat').read_text().rpartition(')')[2].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


def goals(count: int, seed: int) -> np.ndarray:
    """Draw ``count`` joint goals (rad) uniformly within :data:`GOAL_SPREAD` of GOAL."""
    rng = np.random.default_rng(seed)
    return np.array(GOAL) + rng.uniform(-GOAL_SPREAD, GOAL_SPREAD, (count, len(GOAL)))


@dataclasses.dataclass
class Phase:
    """
    The goals of one phase.

    :ivar outcomes: every goal's outcome name (``NO_ANSWER``: none within the call's timeout).
    :ivar planning_times: the successful goals' ``planning_time`` (s).
    :ivar round_trips: the successful goals' round trips (s).
    :ivar reasons: the first reason given for each failed outcome.
    """

    outcomes: list[str] = dataclasses.field(default_factory=list)
    planning_times: list[float] = dataclasses.field(default_factory=list)
    round_trips: list[float] = dataclasses.field(default_factory=list)
    reasons: dict[str, str] = dataclasses.field(default_factory=dict)

    def line(self, name: str) -> str:
        """Describe the phase in a few lines (times in ms)."""
        counts = Counter(self.outcomes)
        text = [f'{name}: {len(self.outcomes)} goals, ' + ', '.join(
            f'{outcome} {n}' for outcome, n in counts.most_common())]
        for label, values in (('planning_time', self.planning_times),
                              ('round trip', self.round_trips)):
            if values:
                p50, p90 = np.percentile(1e3 * np.array(values), [50, 90])
                text.append(f'  {label:<14} median {p50:8.2f} ms, p90 {p90:8.2f} ms')
        text.extend(f'  first {outcome}: {reason}' for outcome, reason in self.reasons.items())
        return '\n'.join(text)


@dataclasses.dataclass
class CloudLoadReport:
    """
    What :func:`run_cloud_load` measured.

    :ivar baseline: the goals without a cloud.
    :ivar loaded: the goals while the cloud streams.
    :ivar rss_kb: the node's VmRSS (kB) by moment (``idle``, ``baseline``, ``start``...).
    :ivar rss_series: the node's VmRSS (kB) after each goal with the cloud.
    :ivar cpu: by phase, the node's CPU seconds and the phase's wall seconds.
    :ivar published: clouds published; ``publish_s`` the seconds they were published over.
    :ivar delivered: the probe's count and seconds from its first to its last cloud.
    :ivar scene_markers: the obstacles the node drew on ``planner_markers`` for the last goal,
        by namespace (:func:`scene_markers`; None: no markers came).
    """

    baseline: Phase = dataclasses.field(default_factory=Phase)
    loaded: Phase = dataclasses.field(default_factory=Phase)
    rss_kb: dict[str, int] = dataclasses.field(default_factory=dict)
    cpu: dict[str, tuple[float, float]] = dataclasses.field(default_factory=dict)
    rss_series: list[int] = dataclasses.field(default_factory=list)
    published: int = 0
    publish_s: float = 0.0
    delivered: dict[str, float] = dataclasses.field(default_factory=dict)
    scene_markers: dict[str, int] | None = None
    problems: list[str] = dataclasses.field(default_factory=list)
    log: str = ''

    def ok(self) -> bool:
        """Tell whether every goal of both phases was answered and nothing else went wrong."""
        every = self.baseline.outcomes + self.loaded.outcomes
        return bool(every) and not self.problems and 'NO_ANSWER' not in every

    def summary(self) -> str:
        """Describe the run in a few lines."""
        lines = [self.baseline.line('without the cloud'), self.loaded.line('with the cloud')]
        both = min(len(self.baseline.planning_times), len(self.loaded.planning_times))
        if both:
            ratio = np.median(self.loaded.planning_times[:both]) / \
                np.median(self.baseline.planning_times[:both])
            lines.append(f'planning_time median with / without the cloud over the same {both} '
                         f'goals: {ratio:.2f} (target <= 2)')
        lines.append('node CPU: ' + ', '.join(
            f'{phase} {cpu:.1f} s in {wall:.1f} s ({100 * cpu / wall:.0f} % of a core)'
            for phase, (cpu, wall) in self.cpu.items() if wall > 0))
        lines.append('node VmRSS: ' + ', '.join(f'{moment} {kb / 1024:.1f} MB'
                                                for moment, kb in self.rss_kb.items()))
        if len(self.rss_series) >= 4:
            half = np.array(self.rss_series[len(self.rss_series) // 2:]) / 1024
            slope = np.polyfit(np.arange(len(half)), half, 1)[0]
            lines.append(f"  VmRSS over the cloud's goals {min(self.rss_series) / 1024:.1f}-"
                         f'{max(self.rss_series) / 1024:.1f} MB; trend over the second half '
                         f'{100 * slope:+.1f} MB per 100 goals')
        rate = self.published / self.publish_s if self.publish_s > 0 else 0.0
        lines.append(f'clouds published: {self.published} in {self.publish_s:.1f} s '
                     f'({rate:.1f} Hz)')
        count, span = self.delivered.get('count', 0), self.delivered.get('span_s', 0.0)
        lines.append(f'clouds delivered to the probe process: {int(count)}'
                     + (f' ({(count - 1) / span:.1f} Hz)' if count > 1 and span > 0 else ''))
        drawn = 'none came' if self.scene_markers is None else ', '.join(
            f'{ns} {n}' for ns, n in sorted(self.scene_markers.items())) or 'no obstacle'
        lines.append(f"obstacles drawn in the last goal's planner_markers: {drawn}")
        lines.extend(f'problem: {problem}' for problem in self.problems)
        return '\n'.join(lines)


#: The marker namespaces of a scene's obstacles (trajga_ros.ros.planner.chain_markers).
SCENE_NAMESPACES = ('boxes', 'cylinders', 'spheres', 'cloud', 'points')


def scene_markers(markers: Any) -> dict[str, int] | None:
    """
    Count the obstacles drawn in a MarkerArray by namespace (None: no markers).

    A marker with points (a sphere list) counts its points, another one counts 1.
    """
    if markers is None:
        return None
    counts: Counter = Counter()
    for m in markers.markers:
        if m.ns in SCENE_NAMESPACES and m.action == 0:
            counts[m.ns] += len(m.points) or 1
    return dict(counts)


def _plan(graph: Any, goal: np.ndarray, phase: Phase, timeout: float) -> None:
    response, round_trip = graph.compute(joint_request(goal, READY), timeout)
    if response is None:
        phase.outcomes.append('NO_ANSWER')
        return
    phase.outcomes.append(response.outcome.name)
    if response.outcome.name != 'SUCCEEDED':
        phase.reasons.setdefault(response.outcome.name, response.outcome.reason)
    else:
        phase.planning_times.append(response.planning_time)
        phase.round_trips.append(round_trip)


def run_cloud_load(points: int = 300_000, rate: float = 10.0, goal_count: int = 200,
                   baseline: int = 50, variants: int = 3, seed: int = 0,
                   call_timeout: float = 30.0, log_dir: Path | None = None,
                   progress: Callable[[str], None] | None = None) -> CloudLoadReport:
    """Run the benchmark (see the module docstring) and return what it measured."""
    isolate_ros_graph()
    from benchmarks.panda_graph import PandaGraph

    say = progress or (lambda text: None)
    report = CloudLoadReport()
    targets = goals(max(goal_count, baseline), seed + 1)
    with tempfile.TemporaryDirectory(prefix='trajga_cloud_load_') as scratch:
        node = start_panda_node(Path(log_dir) if log_dir is not None else Path(scratch))
        say(f'planner_node pid {node.pid}')
        graph, stream, probe = None, None, None
        try:
            graph = PandaGraph()
            missing = graph.wait_ready(node.alive)
            if missing:
                report.problems.append(missing)
                return report
            report.rss_kb['idle'] = process_status(node.pid)[0]
            began, cpu = time.monotonic(), process_cpu_s(node.pid)
            for goal in targets[:baseline]:
                _plan(graph, goal, report.baseline, call_timeout)
            report.cpu['without'] = (process_cpu_s(node.pid) - cpu, time.monotonic() - began)
            report.rss_kb['after baseline'] = process_status(node.pid)[0]
            say(f'baseline done: {len(report.baseline.outcomes)} goals')
            # Both children run for the whole loaded phase (bounded by the calls' timeouts).
            bound = ['--seconds', str(goal_count * call_timeout + 120.0)]
            probe = Child(['probe', *bound])
            stream = Child(['publish', '--points', str(points), '--rate', str(rate),
                            '--variants', str(variants), '--seed', str(seed), *bound])
            if not stream.wait_for('ready', PROBE_WAIT) or \
                    not probe.wait_for('first', PROBE_WAIT):
                report.problems.append(f'the probe saw no cloud within {PROBE_WAIT:g} s of '
                                       f"the publisher's start")
            began, cpu = time.monotonic(), process_cpu_s(node.pid)
            for number, goal in enumerate(targets[:goal_count]):
                _plan(graph, goal, report.loaded, call_timeout)
                report.rss_series.append(process_status(node.pid)[0])
                if number in (0, goal_count // 2, goal_count - 1):
                    moment = {0: 'start', goal_count - 1: 'end'}.get(number, 'middle')
                    report.rss_kb[moment] = process_status(node.pid)[0]
            report.cpu['with the cloud'] = (process_cpu_s(node.pid) - cpu,
                                            time.monotonic() - began)
            say(f'loaded phase done: {len(report.loaded.outcomes)} goals')
            report.scene_markers = scene_markers(graph.latest_markers())
            if not node.alive():
                report.problems.append('the node process ended')
        finally:
            if stream is not None:
                sent = stream.stop()
                report.published, report.publish_s = int(sent.get('count', 0)), \
                    sent.get('span_s', 0.0)
            if probe is not None:
                report.delivered = probe.stop()
            if graph is not None:
                graph.close()
            status = node.stop()
            if status not in (0, None):
                report.problems.append(f'planner_node exited with status {status}')
            report.log = node.output()
    return report


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, or the probe with ``--probe``; return the exit status."""
    parser = argparse.ArgumentParser(prog='python -m benchmarks.cloud_load',
                                     description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('--points', type=int, default=300_000, help='cloud points (300000)')
    parser.add_argument('--rate', type=float, default=10.0, help='clouds per second (10)')
    parser.add_argument('--goals', type=int, default=200, help='goals with the cloud (200)')
    parser.add_argument('--baseline', type=int, default=50, help='goals without it (50)')
    parser.add_argument('--variants', type=int, default=3, help='noise samples in turn (3)')
    parser.add_argument('--seed', type=int, default=0, help='seed of cloud and goals (0)')
    parser.add_argument('--big-shm', action='store_true',
                        help='Fast DDS with a shared-memory segment that holds the cloud '
                        '(benchmarks/fastdds_big_shm.xml), for this process, the node and '
                        'the probe')
    args = parser.parse_args(argv)
    if args.big_shm:  # before any participant: read when the first one is created
        os.environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = str(BIG_SHM_PROFILE)
    if args.points < 1 or args.goals < 1 or args.baseline < 0 or not args.rate > 0:
        parser.error('--points and --goals must be >= 1, --baseline >= 0, --rate > 0')
    load = ' '.join(Path('/proc/loadavg').read_text().split()[:3])
    print(f'cloud load benchmark (Panda, {args.points} points at {args.rate:g} Hz), '
          f'{time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}, load average {load}, '
          f'ROS_DOMAIN_ID {os.environ.get("ROS_DOMAIN_ID", "?")}, DDS profile '
          f'{os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE") or "default"}')
    report = run_cloud_load(args.points, args.rate, args.goals, args.baseline, args.variants,
                            args.seed, progress=lambda text: print(f'cloud_load: {text}',
                                                                   file=sys.stderr, flush=True))
    print(report.summary())
    if not report.ok():
        print('\n'.join(report.log.splitlines()[-30:]), file=sys.stderr)
    return 0 if report.ok() else 1


if __name__ == '__main__':
    sys.exit(main())
