"""
The serial arm of ``robot_description``, built off the executor: pending, ready, or refused.

A chain URDF is read at once (:func:`~trajga_ros.ros.requests.chain_arm.read_chain`: a URDF
without a chain to ``tip_link`` is refused there and nothing changes), then its robot model is
built in a thread of its own (:func:`~trajga_ros.ros.requests.chain_arm.build_arm`), since
covering a new mesh set takes minutes the first time. Until it is ready, :meth:`ChainLoader.state`
says what is being built, and the node refuses chain requests saying so; a newer URDF (or SRDF)
supersedes a build still running (its result is dropped). A build that fails keeps the arm that
was ready before, if any. No rclpy here: the node passes its logger's functions.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
import threading
import time
import traceback

from trajga_ros.ros.requests.chain_arm import build_arm, ChainArm, ChainSource, held_values

#: Seconds :meth:`ChainLoader.stop` waits for a build thread (a covering fit cannot be
#: interrupted; the thread is a daemon and its result is dropped).
STOP_WAIT = 1.0


class ChainLoader:
    """
    Build chain arms in a background thread; the newest source wins.

    :param on_ready: called (in the build thread) with an arm once it is built, newest only.
    :param on_failed: called (in the build thread) with the source's summary and the reason.
    :param held: returns the held joints' latest values (rad or m) by name, at build time.
    """

    def __init__(self, on_ready: Callable[[ChainArm, float], None],
                 on_failed: Callable[[ChainSource, str], None],
                 held: Callable[[], Mapping[str, float]] = dict) -> None:
        self._on_ready = on_ready
        self._on_failed = on_failed
        self._held = held
        self._lock = threading.Lock()
        self._generation = 0
        self._arm: ChainArm | None = None
        self._pending: ChainSource | None = None
        self._threads: list[threading.Thread] = []

    @property
    def arm(self) -> ChainArm | None:
        """The newest arm built, or None."""
        with self._lock:
            return self._arm

    @property
    def pending(self) -> ChainSource | None:
        """The source being built, or None."""
        with self._lock:
            return self._pending

    def load(self, source: ChainSource) -> None:
        """Start building ``source`` (it supersedes a build still running)."""
        with self._lock:
            self._generation += 1
            generation = self._generation
            self._pending = source
            self._threads = [t for t in self._threads if t.is_alive()]
            thread = threading.Thread(target=self._build, args=(source, generation),
                                      name='trajga_chain_build', daemon=True)
            self._threads.append(thread)
        thread.start()

    def drop(self) -> None:
        """Forget the arm and any build running (a two-link URDF replaced the chain)."""
        with self._lock:
            self._generation += 1
            self._pending = None
            self._arm = None

    def stop(self, timeout: float = STOP_WAIT) -> None:
        """Drop builds still running and wait briefly for their threads."""
        with self._lock:
            self._generation += 1
            self._pending = None
            threads = list(self._threads)
        deadline = time.monotonic() + timeout
        for thread in threads:
            thread.join(max(0.0, deadline - time.monotonic()))

    def _build(self, source: ChainSource, generation: int) -> None:
        started = time.monotonic()
        try:
            arm = build_arm(source, held_values(source, self._held()))
        except Exception as exc:  # noqa: BLE001 - the reason reaches the log, the arm stays
            text = ' '.join(str(exc).split()) or type(exc).__name__
            if not isinstance(exc, (ValueError, OSError)):
                text += f' ({type(exc).__name__}; traceback: {traceback.format_exc()})'
            with self._lock:
                current = generation == self._generation
                if current:
                    self._pending = None
            if current:
                self._on_failed(source, text)
            return
        seconds = time.monotonic() - started
        with self._lock:
            if generation != self._generation:
                return  # superseded while it was built
            self._arm, self._pending = arm, None
        self._on_ready(arm, seconds)
