"""
Fixtures of the ROS tests: rclpy contexts, executor threads, node processes, a client node.

Each test gets a fresh context, an executor spun in a thread and joined in teardown, node
processes stopped in teardown even when it fails, and a test client node
(:mod:`support.ros_graph`). Every test collected here gets the ``ros`` marker, so that
``pytest -m "not ros"`` runs the rest without rclpy.

Every process that joins a ROS graph stays on this machine and in a DDS domain of this test
run's own (:func:`trajga_ros.ros.support.processes.isolate_ros_graph`, set here at import,
before anything initialises rclpy; the node processes the tests start inherit it). A domain
chosen by the caller (make, CI) is kept.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
import os
from pathlib import Path
import sys

from trajga_ros.ros.support.processes import isolate_ros_graph

isolate_ros_graph()

# The ROS environment comes first (E402): it is read when a context is initialised.
import pytest  # noqa: E402
import rclpy  # noqa: E402
from rclpy.context import Context  # noqa: E402
from support.ros_graph import config_file, RosGraph  # noqa: E402
from trajga_ros.ros.support.processes import NodeProcess  # noqa: E402

HERE = Path(__file__).parent


def pytest_report_header() -> str:
    return (f'ROS_DOMAIN_ID={os.environ["ROS_DOMAIN_ID"]} '
            f'ROS_AUTOMATIC_DISCOVERY_RANGE={os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"]}')


@pytest.hookimpl(tryfirst=True)  # before -m deselects by marker
def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark every test under test/ros with ``ros``."""
    for item in items:
        if HERE in item.path.parents:
            item.add_marker(pytest.mark.ros)


@pytest.fixture
def ros_context() -> Iterator[Context]:
    """Initialise a fresh context whose nodes read both parameter files."""
    context = Context()
    rclpy.init(context=context, args=['--ros-args',
                                      '--params-file', config_file('planner.yaml'),
                                      '--params-file', config_file('fake_arm.yaml')])
    yield context
    rclpy.try_shutdown(context=context)


@pytest.fixture
def ros_graph(ros_context: Context) -> Iterator[RosGraph]:
    graph = RosGraph(ros_context)
    try:
        yield graph
    finally:
        graph.close()


@pytest.fixture
def node_processes(tmp_path: Path) -> Iterator[Callable[..., NodeProcess]]:
    """Start node executables: each is stopped in teardown, also when the test fails."""
    started: list[NodeProcess] = []

    def start(executable: str, *args: str) -> NodeProcess:
        # The installed console script, as a user runs it (no `python -m` fallback here).
        script = Path(sys.executable).parent / executable
        assert script.is_file(), f'{script} is not installed (pip install -e .)'
        process = NodeProcess(executable, list(args), tmp_path / 'nodes')
        started.append(process)
        return process

    try:
        yield start
    finally:
        for process in reversed(started):
            process.stop()
