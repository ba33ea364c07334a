"""
The time budget of one joint-space plan: a search deadline, a hard limit, affordable certificates.

``max_planning_time`` is a promise. The search (seeds, GA, polish, RRT-Connect, shortcuts) ends
at the *deadline*, ``started + (1 - finish_share) * budget`` (s); no work at all starts after
the *limit*, ``started + budget``. A certificate of a reported path is run in chunks of
:data:`CHUNK` configurations: before each chunk its cost is estimated from the measured seconds
per configuration of the certificates before it, and the chunk is refused (the certificate
fails, :attr:`Budget.refused` says why) when it would end after the limit. A plan may thus
overrun its budget by at most one chunk that took longer than its estimate.

The clock is injectable (any monotonic ``() -> s`` function; tests give a fake one that advances
with the work done), and every check counts in :attr:`Budget.checks`.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: Configurations certified per chunk of a reported path's certificate.
CHUNK = 64


class Budget:
    """
    The clock, deadline and limit of one plan (module docstring).

    :param seconds: ``max_planning_time`` (s).
    :param finish_share: share of ``seconds`` kept after the search for the report (0-1).
    :param clock: monotonic clock (s); default :func:`time.perf_counter`.
    """

    def __init__(self, seconds: float, finish_share: float,
                 clock: Callable[[], float] | None = None) -> None:
        self.clock = time.perf_counter if clock is None else clock
        self.started = self.clock()
        self.deadline = self.started + seconds * (1.0 - finish_share)
        self.limit = self.started + seconds
        #: Estimated seconds per certified configuration (0 before any was measured).
        self.rate = 0.0
        #: Estimated seconds of one GA generation (0 before one was measured).
        self.generation = 0.0
        #: Clock readings taken to decide whether to go on.
        self.checks = 0
        #: True once a certificate was refused for want of time.
        self.refused = False

    def now(self) -> float:
        """Read the clock (s), counting the check."""
        self.checks += 1
        return self.clock()

    def elapsed(self) -> float:
        """Seconds since the plan started."""
        return self.clock() - self.started

    def searching(self) -> bool:
        """Tell whether the search may go on (before the deadline)."""
        return self.now() <= self.deadline

    def affords(self, seconds: float) -> bool:
        """Tell whether work estimated at ``seconds`` (s) would end before the limit."""
        return self.now() + seconds <= self.limit

    def certify(self, certify: Callable[[FloatArray], FloatArray], path: FloatArray) -> bool:
        """
        Certify a path ``(N, n)`` chunk by chunk within the limit (module docstring).

        :param certify: a batch certificate ``(p, N, n) -> (p, N - 1)`` bool (segments).
        :return: True when every segment is certified; False when one is not or when a chunk
            was refused (then :attr:`refused` is set).
        """
        path = np.asarray(path, dtype=float)
        for first in range(0, max(1, len(path) - 1), CHUNK):
            piece = path[first:first + CHUNK + 1]
            if not self.affords(self.rate * len(piece)):
                self.refused = True
                return False
            began = self.clock()
            ok = bool(np.all(certify(piece[None, :, :])))
            spent = (self.clock() - began) / len(piece)
            # The estimate follows the latest measurement up at once, down by halves.
            self.rate = max(spent, 0.5 * self.rate)
            if not ok:
                return False
        return True

    def generation_done(self, seconds: float) -> None:
        """Record that one GA generation took ``seconds`` (s)."""
        self.generation = max(seconds, 0.5 * self.generation)

    def another_generation(self) -> bool:
        """Tell whether one more GA generation (as long as the last) ends by the deadline."""
        return self.now() + self.generation <= self.deadline
