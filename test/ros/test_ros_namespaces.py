"""
Namespaces: the shipped params files apply under any namespace, and two arms run side by side.

First in-process: a node named ``trajga_planner`` or ``fake_arm`` gets every value of the
shipped file whatever its namespace (and a node of another name none: the test tells). Then
two planner + fake arm pairs run as processes in ``/arm1`` and ``/arm2``, as a user starts them
(``--ros-args -r __ns:=/arm1 --params-file config/...``), ``/arm2`` with a second params file
each: a clearance of its own for the planner, and for the fake arm a URDF with other link
lengths and joint names, which it publishes on ``/arm2/robot_description``.
"""

from __future__ import annotations

import array
from collections.abc import Iterator
from pathlib import Path
import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseArray
from nav_msgs.srv import GetPlan
import numpy as np
from numpy.testing import assert_allclose
import pytest
from rcl_interfaces.srv import GetParameters
import rclpy
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_dict_from_yaml_file, parameter_value_to_python
from sensor_msgs.msg import JointState
from support.ros_graph import config_file, LATCHED, RosGraph
from support.urdfs import other_arm_urdf
from support.waiting import WAIT, wait_for
from trajectory_msgs.msg import JointTrajectory
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.support.processes import NodeProcess
import yaml

pytestmark = pytest.mark.timeout(240)

#: The second arm: links of 1.2 and 0.9 m, joints of its own names (from its URDF).
ARM2_LENGTHS = (1.2, 0.9)
ARM2_JOINTS = ('arm2_joint1', 'arm2_joint2')
ARM2_CLEARANCE = 0.05
#: Seconds to wait for four processes to come up on a loaded machine (a liveness bound).
STARTUP = 60.0
TARGET = (-1.8, 0.2)
OBSTACLE = (-0.2, 1.5)


def shipped(name: str) -> dict[str, Any]:
    messages = parameter_dict_from_yaml_file(config_file(name))
    return {key: Parameter.from_parameter_msg(msg).value for key, msg in messages.items()}


def plain(value: Any) -> Any:
    return list(value) if isinstance(value, (list, tuple, array.array)) else value


@pytest.mark.parametrize('file, top', [('planner.yaml', '/**/trajga_planner'),
                                       ('fake_arm.yaml', '/**/fake_arm')])
def test_the_shipped_files_name_their_node_in_any_namespace(file: str, top: str) -> None:
    data = yaml.safe_load(Path(config_file(file)).read_text(encoding='utf-8'))
    assert list(data) == [top]


@pytest.mark.parametrize('namespace', ['/', '/arm1', '/robots/left'])
@pytest.mark.parametrize('file, node_name', [('planner.yaml', 'trajga_planner'),
                                             ('fake_arm.yaml', 'fake_arm')])
def test_a_shipped_file_applies_to_its_node_in_any_namespace(file: str, node_name: str,
                                                             namespace: str) -> None:
    context = Context()
    rclpy.init(context=context, args=['--ros-args', '--params-file', config_file(file)])
    nodes = []
    try:
        # Parameters of the file are declared from the overrides rcl matched to the node.
        node, other = (Node(name, namespace=namespace, context=context,
                            automatically_declare_parameters_from_overrides=True)
                       for name in (node_name, 'someone_else'))
        nodes = [node, other]
        expected = shipped(file)
        got = {name: node.get_parameter(name).value for name in expected
               if node.has_parameter(name)}
        assert set(got) == set(expected)
        for name, value in expected.items():
            assert plain(got[name]) == plain(value), name
        assert not any(other.has_parameter(name) for name in expected)
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)


# --- two arms as processes ---------------------------------------------------------------------

def params_file(path: Path, node: str, values: dict[str, Any]) -> str:
    """Write a params file for ``node`` in any namespace (``/**/node``)."""
    path.write_text(yaml.safe_dump({f'/**/{node}': {'ros__parameters': values}}),
                    encoding='utf-8')
    return str(path)


@pytest.fixture
def two_arms(tmp_path: Path) -> Iterator[dict[str, list[NodeProcess]]]:
    """Start /arm1 (the shipped files) and /arm2 (the shipped files and its own); stop all."""
    urdf2 = other_arm_urdf(*ARM2_LENGTHS, ARM2_JOINTS)
    planner2 = params_file(tmp_path / 'arm2_planner.yaml', 'trajga_planner',
                           {'clearance': ARM2_CLEARANCE})
    arm2 = params_file(tmp_path / 'arm2_fake_arm.yaml', 'fake_arm',
                       {'robot_description': urdf2})
    extra = {'arm1': ([], []), 'arm2': (['--params-file', planner2], ['--params-file', arm2])}
    started: dict[str, list[NodeProcess]] = {}
    try:
        for ns, (planner_extra, arm_extra) in extra.items():
            started[ns] = [
                NodeProcess('planner_node', [
                    '--ros-args', '-r', f'__ns:=/{ns}', '--params-file',
                    config_file('planner.yaml'), *planner_extra, '-p', 'seed:=2'],
                    tmp_path, log_name=f'{ns}_planner_node'),
                NodeProcess('fake_arm_node', [
                    '--ros-args', '-r', f'__ns:=/{ns}', '--params-file',
                    config_file('fake_arm.yaml'), *arm_extra, '-p', 'time_scale:=10.0'],
                    tmp_path, log_name=f'{ns}_fake_arm_node')]
        yield started
    finally:
        for processes in started.values():
            for process in processes:
                process.stop()


class Watcher(Node):
    """Record what both arms publish, by namespace, and call their services."""

    def __init__(self, context: Context) -> None:
        super().__init__('namespaces_watcher', context=context)
        self.lock = threading.Lock()
        self.states: dict[str, list[JointState]] = {'arm1': [], 'arm2': []}
        self.trajectories: dict[str, list[JointTrajectory]] = {'arm1': [], 'arm2': []}
        self.diagnostics: list[DiagnosticStatus] = []
        for ns in self.states:
            self.create_subscription(JointState, f'/{ns}/joint_states',
                                     self._into(self.states[ns]), 10)
            self.create_subscription(JointTrajectory, f'/{ns}/joint_trajectory',
                                     self._into(self.trajectories[ns]), 10)
        self.plan_statuses: list[DiagnosticStatus] = []
        for ns in self.states:
            self.create_subscription(DiagnosticStatus, f'/{ns}/plan_status',
                                     self._into(self.plan_statuses), LATCHED)
        self.create_subscription(DiagnosticArray, '/diagnostics',
                                 lambda msg: self._into(self.diagnostics)(*msg.status), 100)
        # Latched: matches a volatile or a latched subscription, and reaches a late one.
        self.obstacles = self.create_publisher(PoseArray, '/arm1/obstacles', LATCHED)

    def _into(self, records: list[Any]) -> Any:
        def record(*msgs: Any) -> None:
            with self.lock:
                records.extend(msgs)
        return record

    def last_state(self, ns: str) -> JointState | None:
        with self.lock:
            return self.states[ns][-1] if self.states[ns] else None

    def call(self, service: type, name: str, request: Any, timeout: float = 60.0) -> Any:
        client = self.create_client(service, name)
        assert client.wait_for_service(timeout_sec=STARTUP), f'no service {name}'
        future = client.call_async(request)
        assert wait_for(future.done, timeout), f'no answer from {name}'
        return future.result()

    def parameters(self, node: str, names: list[str]) -> dict[str, Any]:
        response = self.call(GetParameters, f'{node}/get_parameters',
                             GetParameters.Request(names=names))
        return {name: parameter_value_to_python(value)
                for name, value in zip(names, response.values)}

    def plan(self, ns: str) -> Any:
        """
        Call ``/<ns>/plan`` from the arm's state to the target; return the response.

        The planner hears the fake arm a moment after this node does (discovery between two
        other processes): a request answered "no joint_states message has been received", or
        refused because the state names the URDF's joints while the planner has not read that
        URDF yet ("lacks joint(s)"), is asked again, within a liveness bound.
        """
        deadline = time.monotonic() + STARTUP
        while True:
            request = GetPlan.Request()
            # Start: the arm's state (empty frame); a unique stamp finds its plan_status.
            request.goal = conversions.pose_stamped(TARGET, 'base_link',
                                                    self.get_clock().now().to_msg())
            response = self.call(GetPlan, f'/{ns}/plan', request)
            stamp = request.goal.header.stamp
            key = f'{stamp.sec}.{stamp.nanosec:09d}'
            found = wait_for(lambda: [values_of(s) for s in list(self.plan_statuses)
                                      if values_of(s).get('request_stamp') == key])
            assert found, f'no plan_status of /{ns}/plan'
            early = ('no joint_states message', 'lacks joint(s)')
            if not any(words in found[0]['reason'] for words in early) \
                    or time.monotonic() > deadline:
                return response
            time.sleep(0.2)

    def named(self, name: str) -> list[DiagnosticStatus]:
        with self.lock:
            return [status for status in self.diagnostics if status.name == name]


def logs(two_arms: dict[str, list[NodeProcess]]) -> str:
    return '\n'.join(f'--- {p.log_path.name}\n{p.output()}'
                     for processes in two_arms.values() for p in processes)


def values_of(status: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


def test_two_namespaced_arms_run_side_by_side_with_their_own_parameters(
        two_arms: dict[str, list[NodeProcess]], ros_graph: RosGraph) -> None:
    watcher = ros_graph.add(Watcher(ros_graph.context))
    start_q = np.array(shipped('fake_arm.yaml')['initial_positions'])
    # Each fake arm starts at the paper's start of the shipped file (the built-in is (0, 0)).
    for ns, joints in (('arm1', ('joint1', 'joint2')), ('arm2', ARM2_JOINTS)):
        assert wait_for(lambda ns=ns: watcher.last_state(ns), STARTUP), logs(two_arms)
        state = watcher.last_state(ns)
        assert tuple(state.name) == joints, ns  # arm2's from its URDF
        assert_allclose(state.position, start_q, atol=1e-12)

    # Each planner has the values of its files; arm2's planner its geometry from the URDF.
    names = ['clearance', 'max_planning_time', 'frame_id']
    arm1 = watcher.parameters('/arm1/trajga_planner', names)
    arm2 = watcher.parameters('/arm2/trajga_planner', names)
    assert arm1 == {name: shipped('planner.yaml')[name] for name in names}
    assert arm2 == {**arm1, 'clearance': ARM2_CLEARANCE}

    # Plans are served on each arm's own names, from each arm's own state and topics.
    assert wait_for(lambda: watcher.obstacles.get_subscription_count() >= 1)
    watcher.obstacles.publish(conversions.points_to_pose_array([OBSTACLE], 'base_link'))
    # In the planners' queues (reliable): taken before the plan call, which needs a round trip.
    assert watcher.obstacles.wait_for_all_acked(Duration(seconds=WAIT))
    paper_arm, arm2_model = TwoLinkArm(), TwoLinkArm(np.array(ARM2_LENGTHS))
    for ns, model, joints in (('arm1', paper_arm, ('joint1', 'joint2')),
                              ('arm2', arm2_model, ARM2_JOINTS)):
        response = watcher.plan(ns)
        path = conversions.path_to_points(response.plan)
        assert len(path), f'/{ns}/plan failed\n{logs(two_arms)}'
        # The path starts where this arm's end effector is: its own geometry.
        assert_allclose(path[0], model.forward(start_q), atol=1e-6)
        assert_allclose(path[-1], TARGET, atol=1e-6)
        assert wait_for(lambda ns=ns: watcher.trajectories[ns], 30.0), ns
        assert tuple(watcher.trajectories[ns][-1].joint_names) == joints
        # The fake arm of this namespace executes it: its end effector ends at the target.
        assert wait_for(lambda ns=ns, model=model: np.allclose(
            model.forward(np.array(watcher.last_state(ns).position)), TARGET, atol=1e-3),
            30.0), (ns, watcher.last_state(ns))
    assert len(watcher.trajectories['arm1']) == len(watcher.trajectories['arm2']) == 1

    # /diagnostics: one status name per planner, from its fully qualified name.
    for ns, source in (('arm1', 'parameters'), ('arm2', 'robot_description: arm2_joint1')):
        name = f'/{ns}/trajga_planner: planning'
        *waited, done = [values_of(s) for s in watcher.named(name)
                         if values_of(s).get('state') == 'done']
        assert all('no joint_states message' in values['reason'] for values in waited), ns
        assert done['outcome'] == 'SUCCEEDED', (ns, done)
        assert done['obstacles'] == ('1' if ns == 'arm1' else '0')
        # The heartbeat after the plan, with its outcome.

        def beats_after(name: str = name, number: str = done['request']) -> list[Any]:
            return [s for s in watcher.named(name) if values_of(s).get('state') == 'idle'
                    and values_of(s)['last_request'] == number]
        assert wait_for(beats_after, 20.0), name
        idle = beats_after()[-1]
        assert values_of(idle)['last_outcome'] == 'SUCCEEDED'
        assert idle.hardware_id == f'/{ns}/trajga_planner'
        assert values_of(idle)['geometry_source'].startswith(source), values_of(idle)
    assert not watcher.named('trajga_planner: planning')
    for processes in two_arms.values():
        for process in processes:
            assert process.alive(), logs(two_arms)
