"""
The cloud's two child processes of :mod:`benchmarks.cloud_load`: its publisher and its probe.

``python -m benchmarks.cloud_stream publish --points N --rate HZ [--variants K] [--seed S]``
publishes ``obstacle_cloud`` (sensor_msgs/PointCloud2, sensor-data QoS, unorganised, x, y, z
float32 and 4 bytes of padding: ``point_step`` 16, like PCL's PointXYZ, frame ``panda_link0``)
at ``HZ``: ``N`` points of a wall, a floor and a table clear of the benchmark's motions
(:func:`benchmarks.cloud.synthetic_points`: 3 mm noise, 5 % NaN), ``K`` noise samples in turn.
``python -m benchmarks.cloud_stream probe`` subscribes to it as the planner node does (best
effort, volatile, depth 1, raw) and counts the clouds delivered. Each runs in its own process,
so that neither the cloud's packing nor its reception competes with the benchmark's client for
one interpreter; each prints ``ready`` (publisher: its subscribers matched) or ``first`` (probe,
at its first cloud), and on SIGINT (or after ``--seconds``) a JSON line: ``count`` and
``span_s`` (s from the first message to the last). :class:`Child` runs them from the benchmark.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
from pathlib import Path
import signal
import subprocess
import sys
import threading
import time
from typing import Any

import numpy as np
from trajga_ros.ros.support.processes import isolate_ros_graph

#: Seconds the publisher waits for its subscribers (the node and the probe) to be matched.
MATCH_WAIT = 30.0
#: The repository root: the children run ``-m benchmarks.cloud_stream`` from there.
ROOT = Path(__file__).resolve().parent.parent


def cloud_bytes(points: np.ndarray) -> bytes:
    """Pack ``(n, 3)`` points (m) as x, y, z float32 and 4 bytes of padding (16 per point)."""
    records = np.zeros((len(points), 4), dtype='<f4')
    records[:, :3] = points
    return records.tobytes()


def cloud_message(data: bytes, count: int) -> Any:
    """Build the PointCloud2 of ``count`` points packed by :func:`cloud_bytes` (panda_link0)."""
    import array

    from sensor_msgs.msg import PointCloud2, PointField
    msg = PointCloud2(height=1, width=count, point_step=16, row_step=16 * count,
                      is_bigendian=False, is_dense=False)
    msg.header.frame_id = 'panda_link0'
    msg.fields = [PointField(name=name, offset=4 * i, datatype=PointField.FLOAT32, count=1)
                  for i, name in enumerate('xyz')]
    msg.data = array.array('B', data)
    return msg


class Child:
    """A child process of this module, its output lines gathered by a thread."""

    def __init__(self, args: list[str]) -> None:
        self.process = subprocess.Popen([sys.executable, '-m', 'benchmarks.cloud_stream',
                                         *args], stdout=subprocess.PIPE, text=True, cwd=ROOT)
        self.lines: list[str] = []
        self._signals = {'ready': threading.Event(), 'first': threading.Event()}
        threading.Thread(target=self._read, name='cloud_stream_output', daemon=True).start()

    def _read(self) -> None:
        for line in self.process.stdout:
            self.lines.append(line.strip())
            if line.strip() in self._signals:
                self._signals[line.strip()].set()

    def wait_for(self, word: str, timeout: float) -> bool:
        """Wait up to ``timeout`` (s) for the line ``ready`` or ``first``."""
        return self._signals[word].wait(timeout)

    def stop(self) -> dict[str, float]:
        """Stop it (SIGINT, SIGKILL if it hangs); return its JSON line ({} when none came)."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
        try:
            self.process.wait(20.0)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(10.0)
        time.sleep(0.1)  # the reader thread takes the last line
        found = [line for line in self.lines if line.startswith('{')]
        return json.loads(found[-1]) if found else {}


def _end(stamps: list[float]) -> None:
    span = stamps[-1] - stamps[0] if stamps else 0.0
    print(json.dumps({'count': len(stamps), 'span_s': span}), flush=True)


def publish(points: int, rate: float, variants: int, seed: int, seconds: float,
            subscribers: int = 2) -> int:
    """
    Publish the cloud at ``rate`` Hz for ``seconds`` or until SIGINT (see the docstring).

    It starts once ``subscribers`` subscriptions are matched, or after :data:`MATCH_WAIT` s.
    """
    isolate_ros_graph()
    import rclpy
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import PointCloud2

    from benchmarks.cloud import synthetic_points

    rng = np.random.default_rng(seed)
    messages = [cloud_message(cloud_bytes(synthetic_points(rng, points)), points)
                for _ in range(max(1, variants))]
    rclpy.init(args=[])
    node = rclpy.create_node('bench_cloud_publisher')
    publisher = node.create_publisher(PointCloud2, 'obstacle_cloud', qos_profile_sensor_data)
    # The first cloud goes out once the node and the probe are matched (bounded wait).
    matched = time.monotonic() + MATCH_WAIT
    while publisher.get_subscription_count() < subscribers and time.monotonic() < matched:
        time.sleep(0.05)
    print('ready', flush=True)
    stamps: list[float] = []
    limit = next_time = time.monotonic()
    limit += seconds
    try:
        while time.monotonic() < limit:
            msg = messages[len(stamps) % len(messages)]
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(time.time_ns(), 10**9)
            publisher.publish(msg)
            stamps.append(time.monotonic())
            next_time += 1.0 / rate
            time.sleep(max(0.0, next_time - time.monotonic()))
    except KeyboardInterrupt:
        pass
    finally:
        _end(stamps)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def probe(seconds: float) -> int:
    """Count the clouds delivered to this process for ``seconds`` or until SIGINT."""
    isolate_ros_graph()
    import rclpy
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import PointCloud2

    stamps: list[float] = []

    def on_cloud(_: bytes) -> None:
        stamps.append(time.monotonic())
        if len(stamps) == 1:
            print('first', flush=True)
    rclpy.init(args=[])
    node = rclpy.create_node('bench_cloud_probe')
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT,
                     durability=DurabilityPolicy.VOLATILE)
    node.create_subscription(PointCloud2, 'obstacle_cloud', on_cloud, qos, raw=True)
    limit = time.monotonic() + seconds
    try:
        while time.monotonic() < limit:
            rclpy.spin_once(node, timeout_sec=0.1)
    except KeyboardInterrupt:
        pass
    finally:
        _end(stamps)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def main(argv: list[str] | None = None) -> int:
    """Run the publisher or the probe; return the exit status."""
    parser = argparse.ArgumentParser(prog='python -m benchmarks.cloud_stream',
                                     description=__doc__.split('\n\n')[0].strip())
    parser.add_argument('role', choices=['publish', 'probe'])
    parser.add_argument('--points', type=int, default=300_000)
    parser.add_argument('--rate', type=float, default=10.0)
    parser.add_argument('--variants', type=int, default=3)
    parser.add_argument('--seed', type=int, default=0)
    parser.add_argument('--seconds', type=float, default=3600.0, help='bound of the run (s)')
    parser.add_argument('--subscribers', type=int, default=2,
                        help='subscriptions to wait for before the first cloud (2)')
    args = parser.parse_args(argv)
    # Ended with the benchmark: SIGINT is sent; SIGTERM (also when the benchmark dies:
    # PR_SET_PDEATHSIG) ends it the same way.
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    if os.getppid() == 1:
        return 1  # the benchmark is already gone
    if args.role == 'probe':
        return probe(args.seconds)
    return publish(args.points, args.rate, args.variants, args.seed, args.seconds,
                   args.subscribers)


if __name__ == '__main__':
    sys.exit(main())
