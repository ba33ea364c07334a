"""
Where a running plan stands, and a throttle that reports it a few times a second.

The GA calls back after every generation, hundreds of times a second: :class:`ProgressThrottle`
lets one :class:`Progress` through per period, so that publishing it stays cheap. No ROS here.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
import math
import time

#: Period (s) of the progress reports: the statuses on /diagnostics and the action's feedback
#: while the GA runs, and the feedback while the arm executes: five a second
#: (diagnostic_updater's default is once a second, but a plan lasts only a few).
PROGRESS_PERIOD = 0.2


@dataclass(frozen=True)
class Progress:
    """
    Where a running plan stands after a generation of the GA.

    :ivar generation: generations evaluated so far (from 1).
    :ivar best_cost: best feasible ``T`` so far (rad), inf while none is feasible.
    :ivar feasible: True once a feasible individual has been found.
    :ivar elapsed_s: seconds since the GA started.
    """

    generation: int
    best_cost: float
    feasible: bool
    elapsed_s: float


class ProgressThrottle:
    """
    Pass on at most one GA progress callback per period; the first one at once.

    :param report: receives the :class:`Progress` let through.
    :param period: seconds between two reports at least.
    :param clock: the monotonic clock (s), injectable for tests.
    """

    def __init__(self, report: Callable[[Progress], None], period: float = PROGRESS_PERIOD,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._report = report
        self._period = period
        self._clock = clock
        self._last = -math.inf

    def __call__(self, generation: int, best_cost: float, feasible: bool,
                 elapsed_s: float) -> None:
        """Report the generation, unless the last report is less than a period old."""
        now = self._clock()
        if now - self._last < self._period:
            return
        self._last = now
        self._report(Progress(generation, best_cost, feasible, elapsed_s))
