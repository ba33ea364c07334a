"""Tests of ros.support.executor: each callback queued once, blocking ones in parallel."""

from __future__ import annotations

from collections.abc import Iterator
import threading
import time

import pytest
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.context import Context
from rclpy.node import Node
from support.waiting import wait_for
from trajga_ros.ros.support.executor import ThreadedExecutor

pytestmark = pytest.mark.timeout(60)


@pytest.fixture
def node(ros_context: Context) -> Iterator[Node]:
    node = Node('executor_test', context=ros_context)
    yield node
    node.destroy_node()


def spin(executor: ThreadedExecutor, node: Node) -> threading.Thread:
    executor.add_node(node)
    thread = threading.Thread(target=executor.spin, daemon=True)
    thread.start()
    return thread


def test_a_fast_timer_keeps_firing_while_a_long_callback_runs(ros_context: Context,
                                                              node: Node) -> None:
    """
    Liveness, not a rate: other callbacks go on while one holds a thread.

    A 200 Hz timer must fire a few times while a callback of another group holds a thread for
    a second (an executor that waits for it, like a single-threaded one, fires it never); how
    many times depends on the machine's load and is not asserted.
    """
    started, finished = threading.Event(), threading.Event()
    ticks_while_blocked = []

    def long_callback() -> None:
        if started.is_set():
            return
        started.set()
        time.sleep(1.0)  # like a service callback waiting for its plan
        finished.set()

    def tick() -> None:
        if started.is_set() and not finished.is_set():
            ticks_while_blocked.append(time.monotonic())

    node.create_timer(0.01, long_callback, callback_group=ReentrantCallbackGroup())
    node.create_timer(1.0 / 200.0, tick)
    executor = ThreadedExecutor(8, context=ros_context)
    thread = spin(executor, node)
    try:
        assert wait_for(finished.is_set, timeout=20.0)
        assert len(ticks_while_blocked) >= 5
    finally:
        executor.shutdown()
        thread.join(5.0)
    assert not thread.is_alive()


def test_blocking_callbacks_run_in_parallel_with_the_others(ros_context: Context,
                                                            node: Node) -> None:
    release = threading.Event()
    blocked = []
    group = ReentrantCallbackGroup()

    lock = threading.Lock()

    def block() -> None:
        with lock:
            if len(blocked) == 3:
                return
            blocked.append(1)
        release.wait(5.0)  # like a service callback waiting for its plan

    ticks = []
    node.create_timer(0.01, block, callback_group=group)
    node.create_timer(0.01, lambda: ticks.append(1))
    executor = ThreadedExecutor(4, context=ros_context)
    thread = spin(executor, node)
    try:
        assert wait_for(lambda: len(blocked) >= 3)  # three threads held by blocking calls
        count = len(ticks)
        assert wait_for(lambda: len(ticks) > count + 10, timeout=2.0)  # the fourth serves
    finally:
        release.set()
        executor.shutdown()
        thread.join(5.0)


def test_a_failing_callback_is_logged_and_spinning_goes_on(ros_context: Context, node: Node,
                                                           capfd: pytest.CaptureFixture) -> None:
    ticks = []

    def fail() -> None:
        ticks.append(1)
        raise RuntimeError('deliberate')

    node.create_timer(0.02, fail)
    executor = ThreadedExecutor(2, context=ros_context)
    thread = spin(executor, node)
    try:
        assert wait_for(lambda: len(ticks) > 5)
    finally:
        executor.shutdown()
        thread.join(5.0)
    assert 'deliberate' in capfd.readouterr().err


def test_shutdown_waits_for_the_callbacks_still_running(ros_context: Context,
                                                        node: Node) -> None:
    """Regression: nodes destroyed right after shutdown pulled handles from under a callback."""
    running, ended = threading.Event(), threading.Event()

    def slow() -> None:
        if running.is_set():
            return
        running.set()
        time.sleep(0.5)
        ended.set()

    node.create_timer(0.01, slow)
    executor = ThreadedExecutor(2, context=ros_context)
    thread = spin(executor, node)
    try:
        assert wait_for(running.is_set)
    finally:
        executor.shutdown()
        thread.join(5.0)
    assert ended.is_set()  # before shutdown returned, not after


def test_spin_until_future_complete(ros_context: Context, node: Node) -> None:
    executor = ThreadedExecutor(2, context=ros_context)
    executor.add_node(node)
    future = executor.create_task(lambda: 42)
    executor.spin_until_future_complete(future, timeout_sec=5.0)
    assert future.result() == 42
    executor.shutdown()


def test_needs_a_thread(ros_context: Context) -> None:
    with pytest.raises(ValueError, match='num_threads'):
        ThreadedExecutor(0, context=ros_context)
