"""Waiting in the ROS tests: poll a condition with a bound."""

from __future__ import annotations

from collections.abc import Callable
import time
from typing import Any

#: Seconds a test waits for discovery, a service or a message before it fails.
WAIT = 10.0


def wait_for(predicate: Callable[[], Any], timeout: float = WAIT, period: float = 0.005) -> Any:
    """Poll ``predicate`` until it returns something truthy (returned) or ``timeout`` ends."""
    deadline = time.monotonic() + timeout
    while True:
        value = predicate()
        if value or time.monotonic() > deadline:
            return value
        time.sleep(period)


#: Seconds a check that nothing happens (no trajectory sent, no second message) lets the graph
#: run first: what a node sent before would have arrived by then on an idle machine.
QUIET = 0.3


def quiet(seconds: float = QUIET) -> None:
    """
    Let the graph run for ``seconds`` before a check that nothing happened.

    Never a synchronisation: it waits for nothing to happen, so a slow machine can only make
    such a check miss a late message, never fail it. Where an arm publishes its states,
    :meth:`support.ros_graph.TestClient.next_states` bounds such a check by the graph's own
    progress instead.
    """
    time.sleep(seconds)
