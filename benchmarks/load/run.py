"""
Load on the planner node: concurrent service calls while targets and obstacles stream in.

``python -m benchmarks.load [--calls 200] [--clients 4] [--period 0.01] [--pause 0.5]``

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
short version in ``test/ros/test_ros_reliability.py`` runs; the client side of the graph is
:mod:`benchmarks.load.graph`, the measurements :mod:`benchmarks.load.report`.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path
import sys
import tempfile
import threading
import time
from typing import Any

import numpy as np
from trajga_ros.io.paths import config_path
from trajga_ros.ros.support.processes import isolate_ros_graph, NodeProcess

from benchmarks.load.report import Call, LoadReport, process_status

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


def _random_target(rng: np.random.Generator) -> tuple[float, float]:
    """Draw a reachable end-effector position (m) of the paper's arm (elbow down)."""
    t1, t2 = rng.uniform(0.3, 2.9), rng.uniform(0.3, 2.6)
    return (math.cos(t1) + math.cos(t1 + t2), math.sin(t1) + math.sin(t1 + t2))


def _random_obstacles(rng: np.random.Generator) -> np.ndarray:
    """0 to 3 point obstacles (m) above the arm's start, where the paper puts its obstacles."""
    count = int(rng.integers(0, 4))
    radii, angles = rng.uniform(1.2, 1.9, count), rng.uniform(1.0, 2.6, count)
    return np.stack([radii * np.cos(angles), radii * np.sin(angles)], axis=1)


class _Load:
    """The running load: the graph (a LoadGraph), the node process, the calls, their bounds."""

    def __init__(self, graph: Any, node: NodeProcess, report: LoadReport, deadline: float,
                 pause: float, call_timeout: float, seed: int) -> None:
        self.graph, self.node, self.report = graph, node, report
        self.deadline, self.pause, self.call_timeout = deadline, pause, call_timeout
        self.seed = seed
        self.done = threading.Event()
        self._queue = iter(report.calls)
        self._lock = threading.Lock()
        self._rng = np.random.default_rng(seed + 2)

    def stream(self, period: float) -> None:
        """Publish a new target and obstacle list every period until the calls are done."""
        rng = np.random.default_rng(self.seed + 1)
        next_time = time.monotonic()
        while not self.done.is_set() and time.monotonic() < self.deadline:
            self.graph.publish_pose(self.graph.target_publisher, _random_target(rng))
            self.graph.publish_obstacles(_random_obstacles(rng))
            self.report.inputs_published += 2
            next_time += period
            time.sleep(max(0.0, next_time - time.monotonic()))

    def call_loop(self, client: int) -> None:
        """Send calls from one client, back to back (or with a random pause), until done."""
        while time.monotonic() < self.deadline:
            with self._lock:
                call = next(self._queue, None)
                goal = _random_target(self._rng)
                wait = self._rng.uniform(0.0, self.pause) if self.pause > 0 else 0.0
            if call is None:
                return
            stamp = self.graph.stamp(call.index + 1)
            future = self.graph.call_plan(client, START, goal, stamp) if call.kind == 'plan' \
                else self.graph.call_latest(client)
            sent = time.monotonic()
            if not self.graph.wait(future, min(self.call_timeout, self.deadline - sent)):
                call.outcome = 'HUNG'
                continue
            call.latency_s = time.monotonic() - sent
            time.sleep(wait)
            try:
                call.rss_kb, call.threads = process_status(self.node.pid)
            except OSError:
                self.report.problems.append(f'the node died during call {call.index}')
                return
            self._read_answer(call, future.result(), stamp)

    def _read_answer(self, call: Call, response: Any, stamp: Any) -> None:
        if call.kind == 'plan_latest':
            call.outcome, _, call.reason = response.message.partition(': ')
        elif response.plan.poses:
            call.outcome = 'SUCCEEDED'
        else:
            call.outcome, call.reason = self.graph.reason(stamp, 2.0) or ('UNKNOWN', '')

    def final_request(self, calls: int) -> str:
        """Plan the paper's case once the storm is over; return its outcome (and reason)."""
        self.graph.publish_obstacles([OBSTACLE])
        time.sleep(0.3)
        stamp = self.graph.stamp(calls + 1)
        future = self.graph.call_plan(0, START, TARGET, stamp)
        if not self.graph.wait(future, self.call_timeout):
            return 'HUNG'
        if future.result().plan.poses:
            return 'SUCCEEDED'
        found = self.graph.reason(stamp, 0.5)
        return f'{found[0]}: {found[1]}' if found else 'FAILED'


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
    from benchmarks.load.graph import LoadGraph

    say = progress or (lambda text: None)
    rng = np.random.default_rng(seed)
    report = LoadReport([Call(i, 'plan' if rng.random() < 0.6 else 'plan_latest')
                         for i in range(calls)])
    deadline = time.monotonic() + deadline_s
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
        graph = None
        try:
            graph = LoadGraph(clients)
            missing = graph.wait_ready(deadline, node.alive)
            if missing:
                report.problems.append(missing)
                return report
            graph.publish_pose(graph.start_publisher, START)
            graph.publish_pose(graph.target_publisher, TARGET)
            time.sleep(0.2)
            report.idle = process_status(node.pid)
            say(f'node idle: RSS {report.idle[0] / 1024:.1f} MB, {report.idle[1]} threads')

            load = _Load(graph, node, report, deadline, pause, call_timeout, seed)
            threads = [threading.Thread(target=load.stream, args=(period,), name='load_stream',
                                        daemon=True)]
            threads += [threading.Thread(target=load.call_loop, args=(i,),
                                         name=f'load_client_{i}', daemon=True)
                        for i in range(clients)]
            load_started = time.monotonic()
            for thread in threads:
                thread.start()
            for thread in threads[1:]:
                thread.join(max(0.0, deadline - time.monotonic()) + call_timeout)
            load.done.set()
            threads[0].join(5.0)
            report.wall_time_s = time.monotonic() - load_started
            say(f'{len(report.answered)}/{calls} calls answered in {report.wall_time_s:.1f} s')
            # The node must still serve a good request once the storm is over.
            report.final = load.final_request(calls)
            report.node_alive = node.alive()
        finally:
            if graph is not None:
                graph.close()
            status = node.stop()
            if status not in (0, None):
                report.problems.append(f'planner_node exited with status {status}')
            report.log = node.output()
    return report


def main(argv: list[str] | None = None) -> int:
    """
    Run the load and print its figures (``python -m benchmarks.load``).

    :return: 0 when every check passed, 1 otherwise.
    """
    parser = argparse.ArgumentParser(prog='python -m benchmarks.load', description=__doc__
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
    print(f'python -m benchmarks.load --calls {args.calls} --clients {args.clients} '
          f'--period {args.period:g} --seed {args.seed} --pause {args.pause:g} (total '
          f'{time.monotonic() - began:.1f} s with start and stop)')
    print(report.summary())
    if not report.ok():
        print('--- planner_node log (last 40 lines) ---', file=sys.stderr)
        print('\n'.join(report.log.splitlines()[-40:]), file=sys.stderr)
    return 0 if report.ok() else 1


if __name__ == '__main__':
    sys.exit(main())
