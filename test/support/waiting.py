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
