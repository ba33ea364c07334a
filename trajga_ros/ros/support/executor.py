"""
A multi-threaded executor that queues each callback once: a work-around for ros2/rclpy#1452.

rclpy's MultiThreadedExecutor (Jazzy, rclpy 7.1) yields a callback's task again on every spin
until a pool thread has started it, and queues it again each time. While the spinning thread
holds the GIL the queue fills with duplicates that the pool threads must wade through, so
callbacks are delayed erratically: on the 2-core machines here a 100 Hz timer dropped to 5 Hz
for seconds, with 2 as with 8 threads. The upstream fix (ros2/rclpy#1547) is not in the Jazzy
releases. This executor is rclpy's design otherwise (its ``wait_for_ready_callbacks``,
callback groups and tasks, unchanged): it queues a task once and, while the task waits for a
free thread, sleeps instead of spinning.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
import threading
import traceback
from typing import Any

from rclpy.exceptions import InvalidHandle
from rclpy.executors import (
    ConditionReachedException,
    Executor,
    ExternalShutdownException,
    ShutdownException,
    TimeoutException,
)
import rclpy.logging
from rclpy.task import Future, Task

#: Seconds the spinning thread sleeps when the next task is still waiting for a thread.
QUEUED_WAIT = 0.01
#: Seconds :meth:`ThreadedExecutor.shutdown` waits at most for the callbacks still running.
SHUTDOWN_WAIT = 10.0


class ThreadedExecutor(Executor):
    """
    Run callbacks in a pool of threads, each ready callback queued once.

    :param num_threads: threads of the pool: callbacks that block (a service waiting for a
        plan) hold one each, so give enough for the blocking ones plus the others.
    :param context: the context, or None for the default one.
    """

    def __init__(self, num_threads: int = 8, *, context: Any = None) -> None:
        super().__init__(context=context)
        if num_threads < 1:
            raise ValueError(f'num_threads must be >= 1, got {num_threads}')
        self._pool = ThreadPoolExecutor(num_threads, thread_name_prefix='ros_callback')
        self._lock = threading.Lock()
        self._idle = threading.Condition(self._lock)
        self._in_pool = 0  # callbacks handed to the pool and not ended
        self._queued: dict[Task, threading.Event] = {}

    def spin_once(self, timeout_sec: float | None = None) -> None:
        """Wait for one ready callback and hand it to the pool."""
        self._spin_once(timeout_sec)

    def spin_once_until_future_complete(self, future: Future,
                                        timeout_sec: Any = None) -> None:
        """Like :meth:`spin_once`, returning early when ``future`` is done."""
        future.add_done_callback(lambda _: self.wake())
        self._spin_once(timeout_sec, future.done)

    def _spin_once(self, timeout_sec: Any, condition: Callable[[], bool] = lambda: False
                   ) -> None:
        try:
            handler, _, _ = self.wait_for_ready_callbacks(timeout_sec, None, condition)
        except (ExternalShutdownException, ShutdownException, TimeoutException,
                ConditionReachedException):
            return
        with self._lock:
            started = self._queued.get(handler)
            fresh = started is None
            if fresh:
                started = self._queued[handler] = threading.Event()
                self._in_pool += 1
        if fresh:
            self._pool.submit(self._run, handler, started)
        else:
            # Yielded again before a thread took it: wait for that rather than queue it twice.
            started.wait(QUEUED_WAIT)

    def _run(self, handler: Task, started: threading.Event) -> None:
        started.set()
        try:
            handler()
        finally:
            # A coroutine that awaits is not done: it is queued again when it is yielded again.
            with self._lock:
                self._queued.pop(handler, None)
                self._in_pool -= 1
                self._idle.notify_all()
        if handler.done() and handler.exception() is not None:
            error = handler.exception()
            if self._is_shutdown and isinstance(error, InvalidHandle):
                # A callback that ended after the shutdown found the executor's or its node's
                # handles destroyed (rclpy's own executor ignores this case too): not an error.
                return
            rclpy.logging.get_logger('trajga_executor').error(
                'a callback raised:\n' + ''.join(traceback.format_exception(error)))

    def shutdown(self, timeout_sec: float | None = None) -> bool:
        """
        Stop taking callbacks, and wait (a bounded time) for those handed to the pool to end.

        Waiting keeps a caller that destroys its nodes next from pulling their handles from
        under a callback; one that blocks longer (a service waiting for its plan) is left to
        end on its own.

        :param timeout_sec: seconds to wait for the spinning and for the running callbacks
            (None: :data:`SHUTDOWN_WAIT` for the callbacks).
        :return: True when the spinning ended within the timeout.
        """
        done = super().shutdown(timeout_sec)
        self._pool.shutdown(wait=False)
        with self._idle:
            self._idle.wait_for(lambda: self._in_pool == 0,
                                SHUTDOWN_WAIT if timeout_sec is None else timeout_sec)
        return done
