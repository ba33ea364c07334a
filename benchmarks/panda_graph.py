"""
A Panda planner node run as a child process, and the benchmark's client side of its graph.

Shared by :mod:`benchmarks.chain_latency` and :mod:`benchmarks.cloud_load`, which measure the
node through its public ROS interface only (issue 19): :func:`start_panda_node` runs the
``planner_node`` executable (``config/planner.yaml``, the Panda's frames, ``-p`` overrides) with
``PR_SET_PDEATHSIG``, so that it dies with this process; :class:`PandaGraph` publishes the
Panda's URDF (mesh names made absolute: a URDF on a topic has no directory) on
``robot_description`` and its SRDF on ``robot_description_semantic`` (both latched), waits for
the heartbeat on ``/diagnostics`` to name the Panda's model as ready, calls
``compute_trajectory`` and reads the latched ``planner_markers``. Importing this module needs no
rclpy; :class:`PandaGraph` imports it when built.
"""

from __future__ import annotations

import os
from pathlib import Path
import sys
import threading
import time
from typing import Any

from trajga_ros.io.paths import config_path
from trajga_ros.ros.client.demo_setup import urdf_text
from trajga_ros.ros.support.processes import NodeProcess

PANDA = config_path('robots', 'panda')
JOINTS = tuple(f'panda_joint{i}' for i in range(1, 8))
#: The Panda's ready pose and a goal whose straight joint line is free (rad).
READY = (0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785)
GOAL = (0.5, -0.4, 0.2, -2.0, 0.1, 1.8, 0.6)
#: The node's parameters beyond config/planner.yaml (as test/ros/test_ros_chain_planner.py).
PANDA_PARAMETERS = {'frame_id': 'panda_link0', 'tip_link': 'panda_hand', 'clearance': 0.005,
                    'max_joint_state_age': 0.0, 'max_planning_time': 5.0, 'seed': 3}
#: Seconds the Panda's model may take to be ready (covering cache warm: ~1 s; cold ~100 s).
MODEL_WAIT = 300.0

#: Runs the executable with PR_SET_PDEATHSIG: the kernel kills it if this process dies.
_LAUNCHER = """
import ctypes, os, signal, sys
ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
if os.getppid() != int(sys.argv[1]):
    sys.exit(1)
os.execv(sys.argv[2], sys.argv[2:])
"""


def panda_urdf() -> str:
    """Return the shipped Panda's URDF with every mesh name absolute (``file://``)."""
    return urdf_text(PANDA / 'panda.urdf')


def panda_srdf() -> str:
    """Return the shipped Panda's SRDF."""
    return (PANDA / 'panda.srdf').read_text(encoding='utf-8')


def _parameter_text(value: Any) -> str:
    if isinstance(value, bool):
        return 'true' if value else 'false'
    return repr(value) if isinstance(value, float) else str(value)


def start_panda_node(log_dir: Path, **overrides: Any) -> NodeProcess:
    """
    Start ``planner_node`` for the Panda as a child process of this one.

    It inherits this process's environment (``isolate_ros_graph`` first: the graph stays on
    this machine). Call it from the main thread: ``PR_SET_PDEATHSIG`` follows the forking thread.

    :param log_dir: where ``planner_node.log`` goes.
    :param overrides: parameters on top of :data:`PANDA_PARAMETERS`.
    """
    values = {**PANDA_PARAMETERS, **overrides}
    args = ['--ros-args', '--params-file', str(config_path('planner.yaml'))]
    for name, value in values.items():
        args += ['-p', f'{name}:={_parameter_text(value)}']
    return NodeProcess('planner_node', args, log_dir,
                       launcher=[sys.executable, '-c', _LAUNCHER, str(os.getpid())])


def joint_request(goal: Any, start: Any = READY) -> Any:
    """
    Build a ``compute_trajectory`` request from ``start`` to the joint goal ``goal`` (rad).

    The start is given (``start_joints``, ``use_current_state`` false): no joint_states needed.
    """
    from sensor_msgs.msg import JointState
    from trajga_interfaces.srv import ComputeTrajectory

    request = ComputeTrajectory.Request(use_current_state=False)
    request.goal_joints = JointState(name=list(JOINTS), position=[float(v) for v in goal])
    request.start_joints = JointState(name=list(JOINTS), position=[float(v) for v in start])
    return request


class PandaGraph:
    """
    The benchmark's nodes in a context of their own, spun by one executor thread.

    :param namespace: the planner's namespace ('' for the root).
    """

    def __init__(self, namespace: str = '') -> None:
        from diagnostic_msgs.msg import DiagnosticArray
        import rclpy
        from rclpy.context import Context
        from rclpy.qos import (
            DurabilityPolicy,
            QoSProfile,
            ReliabilityPolicy,
        )
        from std_msgs.msg import String
        from trajga_interfaces.srv import ComputeTrajectory
        from trajga_ros.ros.support.executor import ThreadedExecutor

        self._rclpy = rclpy
        self.context = Context()
        rclpy.init(args=[], context=self.context)
        self._executor = ThreadedExecutor(4, context=self.context)
        self._lock = threading.Lock()
        self.arm = ''
        self._nodes = []
        self._prefix = prefix = f'/{namespace.strip("/")}/' if namespace.strip('/') else ''
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.node = self._add(rclpy.create_node('bench_client', context=self.context))
        self._description = self.node.create_publisher(String, prefix + 'robot_description',
                                                       latched)
        self._semantic = self.node.create_publisher(
            String, prefix + 'robot_description_semantic', latched)
        self._compute = self.node.create_client(ComputeTrajectory,
                                                prefix + 'compute_trajectory')
        self.node.create_subscription(DiagnosticArray, '/diagnostics', self._on_diagnostics, 100)
        self._spinner = threading.Thread(target=self._executor.spin, name='bench_executor',
                                         daemon=True)
        self._spinner.start()

    def _add(self, node: Any) -> Any:
        self._nodes.append(node)
        self._executor.add_node(node)
        return node

    def _on_diagnostics(self, msg: Any) -> None:
        for status in msg.status:
            if status.name.endswith(': planning'):
                values = {kv.key: kv.value for kv in status.values}
                if values.get('state') == 'idle' and 'arm' in values:
                    with self._lock:
                        self.arm = values['arm']

    def publish_panda(self) -> None:
        """Publish the Panda's SRDF and URDF (latched)."""
        from std_msgs.msg import String
        self._semantic.publish(String(data=panda_srdf()))
        self._description.publish(String(data=panda_urdf()))

    def wait_ready(self, alive: Any, timeout: float = MODEL_WAIT) -> str:
        """
        Wait until the service is there and the heartbeat names the Panda's model as ready.

        :param alive: returns False once the node process has ended.
        :return: '' when ready, else what is missing.
        """
        limit = time.monotonic() + timeout
        while time.monotonic() < limit and alive():
            if self._compute.service_is_ready():
                break
            time.sleep(0.1)
        else:
            return 'no compute_trajectory service' if alive() else 'the node process ended'
        self.publish_panda()
        while time.monotonic() < limit and alive():
            with self._lock:
                arm = self.arm
            if arm.startswith('serial arm panda') and 'building' not in arm:
                return ''
            time.sleep(0.1)
        return f'the Panda model is not ready (heartbeat arm: {self.arm!r})' if alive() \
            else 'the node process ended'

    def latest_markers(self, timeout: float = 10.0) -> Any:
        """
        Return the latched ``planner_markers`` (the latest request's picture), None in time.

        Subscribed only for this call: a MarkerArray of a covering is large to deserialise.
        """
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from visualization_msgs.msg import MarkerArray
        got: list[Any] = []
        arrived = threading.Event()

        def on_markers(msg: Any) -> None:
            got.append(msg)
            arrived.set()
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        subscription = self.node.create_subscription(MarkerArray, self._prefix + 'planner_markers',
                                                     on_markers, latched)
        try:
            arrived.wait(timeout)
        finally:
            self.node.destroy_subscription(subscription)
        return got[0] if got else None

    def compute(self, request: Any, timeout: float = 60.0) -> tuple[Any, float]:
        """
        Call ``compute_trajectory``; return the response (None: no answer) and the round trip (s).

        The round trip is from the call to the future's completion (the executor's thread).
        """
        done = threading.Event()
        stamps: list[float] = []

        def finished(_: Any) -> None:
            stamps.append(time.perf_counter())
            done.set()
        started = time.perf_counter()
        future = self._compute.call_async(request)
        future.add_done_callback(finished)
        if not done.wait(timeout):
            return None, time.perf_counter() - started
        return future.result(), stamps[0] - started

    def close(self) -> None:
        """Stop the executor, destroy the nodes and shut the context down."""
        self._executor.shutdown()
        self._spinner.join(10.0)
        for node in reversed(self._nodes):
            node.destroy_node()
        self._rclpy.try_shutdown(context=self.context)
