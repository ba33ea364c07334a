"""
Load on the planner node: concurrent service calls while targets and obstacles stream in.

``python -m trajga_ros.ros.load [--calls 200] [--clients 4] [--period 0.01] [--pause 0.5]``

Starts ``planner_node`` as a process (``config/planner.yaml``), then ``--clients`` client nodes
call ``plan`` (nav_msgs/GetPlan, a random target from the paper's start) and ``plan_latest``
(std_srvs/Trigger) back to back, ``--calls`` calls in all, while a publisher sends a new random
``target_pose`` and a new random ``obstacles`` list every ``--period`` seconds. A client pauses
up to ``--pause`` seconds after each answer; every newer request preempts the running plan, so
with ``--pause 0`` nearly every call ends PREEMPTED: a preemption storm. Checked:
every call is answered within its bound (``--call-timeout``) with a plan or a clear failure (a
GetPlan failure's reason is read from ``plan_status`` or ``/diagnostics``, matched by the goal's
stamp), and afterwards the node still plans the paper's one-obstacle case. Printed: outcomes,
latency percentiles, and the node's resident memory (VmRSS) and thread count from
``/proc/<pid>/status`` over the first and the last hundred calls (or halves, for fewer calls).

Everything is bounded: a fixed number of calls, a deadline for the whole run, and the node
process is stopped (SIGINT, then SIGKILL) at the end whatever happens; it is also killed by the
kernel should this process die first (``PR_SET_PDEATHSIG``). All traffic stays on this machine:
``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` and a ``ROS_DOMAIN_ID`` of its own, unless the
caller set one. Exit status 0 when every check passed, 1 otherwise. :func:`run_load` is what the
short version in ``test/test_ros_reliability.py`` runs.
"""

from __future__ import annotations

import argparse
from collections import Counter
from dataclasses import dataclass, field
import math
import os
from pathlib import Path
import sys
import tempfile
import threading
import time
from typing import Any

import numpy as np

#: The paper's one-obstacle case: the final request, which must succeed.
START, TARGET, OBSTACLE = (1.7, 0.8), (-1.8, 0.2), (-0.2, 1.5)

#: Runs ``planner_node`` with PR_SET_PDEATHSIG: the kernel kills it if this process dies
#: (e.g. a test run killed by its timeout), so that no node outlives the load.
_LAUNCHER = """
import ctypes, os, signal, sys
ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
if os.getppid() != int(sys.argv[1]):
    sys.exit(1)  # the parent is already gone
os.execv(sys.argv[2], sys.argv[2:])
"""


def isolate_ros_graph() -> None:
    """Keep this process and its children on this machine, in a DDS domain of their own."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    if not os.environ.get('ROS_DOMAIN_ID', '').strip():
        os.environ['ROS_DOMAIN_ID'] = str(os.getpid() % 90 + 10)


def process_status(pid: int) -> tuple[int, int]:
    """
    Read a process's resident memory and thread count from ``/proc/<pid>/status``.

    :return: ``(VmRSS in kB, Threads)``.
    """
    fields = {}
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        key, _, value = line.partition(':')
        fields[key] = value.split()
    return int(fields['VmRSS'][0]), int(fields['Threads'][0])


@dataclass
class Call:
    """
    One service call of the load.

    :ivar index: its number, from 0, in the order the calls were sent.
    :ivar kind: ``plan`` or ``plan_latest``.
    :ivar latency_s: seconds from sending to the answer (None: no answer in time).
    :ivar outcome: the outcome name (``SUCCEEDED``, ``PREEMPTED``...), or ``UNKNOWN`` for a
        GetPlan failure whose reason was never seen.
    :ivar reason: the reason of a failure.
    :ivar rss_kb: the node's VmRSS (kB) when the answer came.
    :ivar threads: the node's thread count when the answer came.
    """

    index: int
    kind: str
    latency_s: float | None = None
    outcome: str = ''
    reason: str = ''
    rss_kb: int = 0
    threads: int = 0


@dataclass
class LoadReport:
    """
    What :func:`run_load` measured.

    :ivar calls: every call, in the order sent.
    :ivar wall_time_s: seconds from the first call sent to the last answer.
    :ivar inputs_published: target and obstacle messages published during the load.
    :ivar idle: the node's ``(VmRSS kB, Threads)`` before the first call.
    :ivar final: the outcome of the final good request (``SUCCEEDED`` expected).
    :ivar node_alive: True when the node still ran at the end.
    :ivar log: the node's log (for a failure report).
    """

    calls: list[Call]
    wall_time_s: float = 0.0
    inputs_published: int = 0
    idle: tuple[int, int] = (0, 0)
    final: str = ''
    node_alive: bool = False
    log: str = ''
    problems: list[str] = field(default_factory=list)

    @property
    def answered(self) -> list[Call]:
        """The calls answered in time."""
        return [call for call in self.calls if call.latency_s is not None]

    @property
    def hung(self) -> list[Call]:
        """The calls not answered within their bound."""
        return [call for call in self.calls if call.latency_s is None]

    @property
    def unclear(self) -> list[Call]:
        """Answered failures without a reason the caller could read."""
        return [call for call in self.answered
                if call.outcome != 'SUCCEEDED' and (call.outcome == 'UNKNOWN' or not call.reason)]

    def window(self, first: bool) -> list[Call]:
        """Return the first or last hundred answered calls (halves when fewer than 200)."""
        answered = sorted(self.answered, key=lambda call: call.index)
        size = min(100, max(1, len(answered) // 2))
        return answered[:size] if first else answered[-size:]

    def ok(self) -> bool:
        """Tell whether every call was answered clearly and the node served a final request."""
        return (not self.hung and not self.unclear and self.final == 'SUCCEEDED'
                and self.node_alive and not self.problems)

    def summary(self) -> str:
        """Describe the run in a few lines (times in s, memory in MB)."""
        latencies = np.array([call.latency_s for call in self.answered])
        lines = [f'calls: {len(self.answered)}/{len(self.calls)} answered, '
                 f'{len(self.hung)} hung, {len(self.unclear)} without a clear reason; '
                 f'{self.inputs_published} target/obstacle messages published; '
                 f'wall time {self.wall_time_s:.1f} s']
        outcomes = Counter(call.outcome for call in self.answered)
        lines.append('outcomes: ' + ', '.join(f'{name} {count}'
                                              for name, count in outcomes.most_common()))
        if len(latencies):
            p50, p90, p99 = np.percentile(latencies, [50, 90, 99])
            lines.append(f'latency (s): p50 {p50:.3f}, p90 {p90:.3f}, p99 {p99:.3f}, '
                         f'max {latencies.max():.3f}')
            for kind in ('plan', 'plan_latest'):
                some = np.array([c.latency_s for c in self.answered if c.kind == kind])
                if len(some):
                    lines.append(f'  {kind}: {len(some)} calls, p50 {np.median(some):.3f}, '
                                 f'p90 {np.percentile(some, 90):.3f}, max {some.max():.3f}')
        lines.append(f'node idle before the load: RSS {self.idle[0] / 1024:.1f} MB, '
                     f'{self.idle[1]} threads')
        for name, first in (('first', True), ('last', False)):
            calls = self.window(first)
            if calls:
                rss = np.array([call.rss_kb for call in calls]) / 1024
                threads = np.array([call.threads for call in calls])
                lines.append(f'node over the {name} {len(calls)} calls (#{calls[0].index + 1}-'
                             f'#{calls[-1].index + 1}): RSS {rss.min():.1f}-{rss.max():.1f} MB '
                             f'(median {np.median(rss):.1f}), threads {threads.min()}-'
                             f'{threads.max()}')
        lines.append(f'final request (the paper\'s case): {self.final or "not run"}; node '
                     f'{"alive" if self.node_alive else "NOT RUNNING"}')
        lines.extend(f'problem: {problem}' for problem in self.problems)
        return '\n'.join(lines)


def _random_target(rng: np.random.Generator) -> tuple[float, float]:
    """Draw a reachable end-effector position (m) of the paper's arm (elbow down)."""
    t1, t2 = rng.uniform(0.3, 2.9), rng.uniform(0.3, 2.6)
    return (math.cos(t1) + math.cos(t1 + t2), math.sin(t1) + math.sin(t1 + t2))


def _random_obstacles(rng: np.random.Generator) -> np.ndarray:
    """0 to 3 point obstacles (m) above the arm's start, where the paper puts its obstacles."""
    count = int(rng.integers(0, 4))
    radii, angles = rng.uniform(1.2, 1.9, count), rng.uniform(1.0, 2.6, count)
    return np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)


def run_load(calls: int = 200, clients: int = 4, period: float = 0.01, seed: int = 0,
             pause: float = 0.0, max_planning_time: float = 2.0, call_timeout: float = 30.0,
             deadline_s: float = 600.0, log_dir: Path | None = None,
             progress: Any = None) -> LoadReport:
    """
    Start a planner node, load it, stop it; see the module docstring.

    :param calls: service calls in all.
    :param clients: concurrent client nodes (one thread each).
    :param period: seconds between two new targets (and obstacle lists).
    :param seed: seed of the random targets, obstacles and call kinds.
    :param pause: a client waits a random time in ``[0, pause]`` (s) after each answer; 0 calls
        back to back (every call preempts the one before: a preemption storm).
    :param max_planning_time: the node's budget per plan (s); it answers a call within this
        plus its 10 s grace.
    :param call_timeout: seconds a call may take before it counts as hung.
    :param deadline_s: bound of the whole run (s): no call is sent after it.
    :param log_dir: where the node's log goes (default: a temporary directory).
    :param progress: called with a line of text now and then (default: nothing).
    :return: the measurements.
    """
    isolate_ros_graph()
    # rclpy only here: importing this module must not need ROS (test collection, --help).
    from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
    from geometry_msgs.msg import PoseArray, PoseStamped
    from nav_msgs.srv import GetPlan
    import rclpy
    from rclpy.context import Context
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_srvs.srv import Trigger
    from trajga_ros.io.paths import config_path
    from trajga_ros.ros import conversions
    from trajga_ros.ros.executor import ThreadedExecutor
    from trajga_ros.ros.processes import NodeProcess

    say = progress or (lambda text: None)
    rng = np.random.default_rng(seed)
    report = LoadReport([Call(i, 'plan' if rng.random() < 0.6 else 'plan_latest')
                         for i in range(calls)])
    started = time.monotonic()
    deadline = started + deadline_s
    with tempfile.TemporaryDirectory(prefix='trajga_load_') as scratch:
        logs = Path(log_dir) if log_dir is not None else Path(scratch)
        logs.mkdir(parents=True, exist_ok=True)
        # Started from the calling thread: PR_SET_PDEATHSIG follows the thread that forks.
        node = NodeProcess('planner_node',
                           ['--ros-args', '--params-file', str(config_path('planner.yaml')),
                            '-p', 'seed:=1', '-p',
                            f'max_planning_time:={float(max_planning_time)}'], logs,
                           launcher=[sys.executable, '-c', _LAUNCHER, str(os.getpid())])
        say(f'planner_node pid {node.pid}, ROS_DOMAIN_ID {os.environ["ROS_DOMAIN_ID"]}')
        context = Context()
        rclpy.init(args=[], context=context)
        executor = ThreadedExecutor(2 * clients + 2, context=context)
        spinner = threading.Thread(target=executor.spin, name='load_executor', daemon=True)
        latched = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        reasons: dict[str, tuple[str, str]] = {}
        reasons_lock = threading.Lock()

        def record(status: DiagnosticStatus) -> None:
            values = {kv.key: kv.value for kv in status.values}
            if values.get('request_stamp') and values.get('outcome'):
                with reasons_lock:
                    reasons[values['request_stamp']] = (values['outcome'], values['reason'])

        nodes = []
        try:
            inputs = Node('load_inputs', context=context)
            nodes.append(inputs)
            inputs.create_subscription(DiagnosticStatus, 'plan_status', record, latched)
            inputs.create_subscription(
                DiagnosticArray, '/diagnostics',
                lambda msg: [record(status) for status in msg.status], 1000)
            target_publisher = inputs.create_publisher(PoseStamped, 'target_pose', 10)
            start_publisher = inputs.create_publisher(PoseStamped, 'start_pose', 10)
            obstacle_publisher = inputs.create_publisher(PoseArray, 'obstacles', 10)
            callers = [Node(f'load_client_{i}', context=context) for i in range(clients)]
            nodes.extend(callers)
            services = [(c.create_client(GetPlan, 'plan'), c.create_client(Trigger, 'plan_latest'))
                        for c in callers]
            for each in nodes:
                executor.add_node(each)
            spinner.start()
            for plan_client, latest_client in services:
                for client in (plan_client, latest_client):
                    if not client.wait_for_service(timeout_sec=max(1.0, deadline
                                                                   - time.monotonic())):
                        report.problems.append(f'no service {client.srv_name}')
                        return report
            for publisher in (target_publisher, start_publisher, obstacle_publisher):
                while publisher.get_subscription_count() < 1:
                    if time.monotonic() > deadline or not node.alive():
                        report.problems.append(f'nobody subscribes {publisher.topic_name}')
                        return report
                    time.sleep(0.01)
            start_publisher.publish(conversions.pose_stamped(START, 'base_link'))
            target_publisher.publish(conversions.pose_stamped(TARGET, 'base_link'))
            time.sleep(0.2)
            report.idle = process_status(node.pid)
            say(f'node idle: RSS {report.idle[0] / 1024:.1f} MB, {report.idle[1]} threads')

            done = threading.Event()
            published = [0]

            def stream() -> None:
                # Targets and obstacles every period, until the calls are done (bounded).
                stream_rng = np.random.default_rng(seed + 1)
                next_time = time.monotonic()
                while not done.is_set() and time.monotonic() < deadline:
                    target_publisher.publish(conversions.pose_stamped(
                        _random_target(stream_rng), 'base_link'))
                    obstacle_publisher.publish(conversions.points_to_pose_array(
                        _random_obstacles(stream_rng), 'base_link'))
                    published[0] += 2
                    next_time += period
                    time.sleep(max(0.0, next_time - time.monotonic()))

            queue = iter(report.calls)
            queue_lock = threading.Lock()
            call_rng = np.random.default_rng(seed + 2)

            def call_loop(index: int) -> None:
                plan_client, latest_client = services[index]
                while time.monotonic() < deadline:
                    with queue_lock:
                        call = next(queue, None)
                        goal = _random_target(call_rng)
                        wait = call_rng.uniform(0.0, pause) if pause > 0 else 0.0
                    if call is None:
                        return
                    answer = threading.Event()
                    if call.kind == 'plan':
                        request = GetPlan.Request()
                        stamp = conversions.time_from_nanoseconds((call.index + 1) * 1000)
                        request.goal = conversions.pose_stamped(goal, 'base_link', stamp)
                        request.start = conversions.pose_stamped(START, 'base_link')
                        future = plan_client.call_async(request)
                    else:
                        future = latest_client.call_async(Trigger.Request())
                    sent = time.monotonic()
                    future.add_done_callback(lambda _: answer.set())
                    if not answer.wait(min(call_timeout, max(0.0, deadline - sent))):
                        call.outcome = 'HUNG'
                        continue
                    call.latency_s = time.monotonic() - sent
                    time.sleep(wait)
                    try:
                        call.rss_kb, call.threads = process_status(node.pid)
                    except OSError:
                        report.problems.append(f'the node died during call {call.index}')
                        return
                    response = future.result()
                    if call.kind == 'plan_latest':
                        call.outcome, _, call.reason = response.message.partition(': ')
                    elif response.plan.poses:
                        call.outcome = 'SUCCEEDED'
                    else:
                        key = f'{stamp.sec}.{stamp.nanosec:09d}'
                        limit = time.monotonic() + 2.0
                        while True:
                            with reasons_lock:
                                found = reasons.get(key)
                            if found or time.monotonic() > limit:
                                break
                            time.sleep(0.005)
                        call.outcome, call.reason = found or ('UNKNOWN', '')

            threads = [threading.Thread(target=stream, name='load_stream', daemon=True)]
            threads += [threading.Thread(target=call_loop, args=(i,), name=f'load_client_{i}',
                                         daemon=True) for i in range(clients)]
            load_started = time.monotonic()
            for thread in threads:
                thread.start()
            for thread in threads[1:]:
                thread.join(max(0.0, deadline - time.monotonic()) + call_timeout)
            done.set()
            threads[0].join(5.0)
            report.wall_time_s = time.monotonic() - load_started
            report.inputs_published = published[0]
            say(f'{len(report.answered)}/{calls} calls answered in {report.wall_time_s:.1f} s')

            # The node must still serve a good request once the storm is over.
            obstacle_publisher.publish(conversions.points_to_pose_array([OBSTACLE], 'base_link'))
            time.sleep(0.3)
            request = GetPlan.Request()
            stamp = conversions.time_from_nanoseconds((calls + 1) * 1000)
            request.goal = conversions.pose_stamped(TARGET, 'base_link', stamp)
            request.start = conversions.pose_stamped(START, 'base_link')
            future = services[0][0].call_async(request)
            answer = threading.Event()
            future.add_done_callback(lambda _: answer.set())
            if answer.wait(call_timeout):
                report.final = 'SUCCEEDED' if future.result().plan.poses else 'FAILED'
                if report.final == 'FAILED':
                    time.sleep(0.5)
                    with reasons_lock:
                        found = reasons.get(f'{stamp.sec}.{stamp.nanosec:09d}')
                    if found:
                        report.final = f'{found[0]}: {found[1]}'
            else:
                report.final = 'HUNG'
            report.node_alive = node.alive()
        finally:
            executor.shutdown()
            if spinner.is_alive():
                spinner.join(10.0)
            for each in nodes:
                each.destroy_node()
            rclpy.try_shutdown(context=context)
            status = node.stop()
            if status not in (0, None):
                report.problems.append(f'planner_node exited with status {status}')
            report.log = node.output()
    return report


def main(argv: list[str] | None = None) -> int:
    """
    Run the load and print its figures (``python -m trajga_ros.ros.load``).

    :return: 0 when every check passed, 1 otherwise.
    """
    parser = argparse.ArgumentParser(prog='python -m trajga_ros.ros.load', description=__doc__
                                     .split('\n\n')[0].strip())
    parser.add_argument('--calls', type=int, default=200, help='service calls (default 200)')
    parser.add_argument('--clients', type=int, default=4, help='concurrent clients (4)')
    parser.add_argument('--period', type=float, default=0.01,
                        help='seconds between new targets and obstacles (0.01)')
    parser.add_argument('--seed', type=int, default=0, help='seed of the random inputs (0)')
    parser.add_argument('--pause', type=float, default=0.5,
                        help='each client pauses a random time up to this long (s) after an '
                        'answer (default 0.5; 0: back to back, a preemption storm)')
    parser.add_argument('--max-planning-time', type=float, default=2.0,
                        help="the node's max_planning_time (s, default 2.0)")
    parser.add_argument('--call-timeout', type=float, default=30.0,
                        help='seconds after which a call counts as hung (30)')
    parser.add_argument('--deadline', type=float, default=600.0,
                        help='bound of the whole run (s, default 600)')
    args = parser.parse_args(argv)
    if args.calls < 1 or args.clients < 1 or not args.period > 0:
        parser.error('--calls and --clients must be >= 1 and --period > 0')

    def say(text: str) -> None:
        print(f'load: {text}', file=sys.stderr, flush=True)

    began = time.monotonic()
    report = run_load(args.calls, args.clients, args.period, args.seed, args.pause,
                      args.max_planning_time, args.call_timeout, args.deadline, progress=say)
    print(f'python -m trajga_ros.ros.load --calls {args.calls} --clients {args.clients} '
          f'--period {args.period:g} --seed {args.seed} --pause {args.pause:g} (total '
          f'{time.monotonic() - began:.1f} s with start and stop)')
    print(report.summary())
    if not report.ok():
        print('--- planner_node log (last 40 lines) ---', file=sys.stderr)
        print('\n'.join(report.log.splitlines()[-40:]), file=sys.stderr)
    return 0 if report.ok() else 1


if __name__ == '__main__':
    sys.exit(main())
