"""
What the load script measures: every call, the node's memory and threads, and the verdict.

:class:`LoadReport` holds one :class:`Call` per service call of
:func:`benchmarks.load.run.run_load` and tells whether the load passed: every call answered
within its bound with a plan or a failure whose reason the caller could read, and the node still
serving a good request at the end. No ROS here.
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


def process_status(pid: int) -> tuple[int, int]:
    """
    Read a process's resident memory and thread count from ``/proc/<pid>/status``.

    :return: ``(VmRSS in kB, Threads)``.
    """
    fields = {}
    for line in Path(f'/proc/{pid}/status').read_text().splitlines():
        key, _, value = line.partition(':')
        fields[key] = value.split()
    return int(fields['VmRSS'][0]), int(fields['Threads'][0])


@dataclass
class Call:
    """
    One service call of the load.

    :ivar index: its number, from 0, in the order the calls were sent.
    :ivar kind: ``plan`` or ``plan_latest``.
    :ivar latency_s: seconds from sending to the answer (None: no answer in time).
    :ivar outcome: the outcome name (``SUCCEEDED``, ``PREEMPTED``...), or ``UNKNOWN`` for a
        GetPlan failure whose reason was never seen.
    :ivar reason: the reason of a failure.
    :ivar rss_kb: the node's VmRSS (kB) when the answer came.
    :ivar threads: the node's thread count when the answer came.
    """

    index: int
    kind: str
    latency_s: float | None = None
    outcome: str = ''
    reason: str = ''
    rss_kb: int = 0
    threads: int = 0


@dataclass
class LoadReport:
    """
    What :func:`benchmarks.load.run.run_load` measured.

    :ivar calls: every call, in the order sent.
    :ivar wall_time_s: seconds from the first call sent to the last answer.
    :ivar inputs_published: target and obstacle messages published during the load.
    :ivar idle: the node's ``(VmRSS kB, Threads)`` before the first call.
    :ivar final: the outcome of the final good request (``SUCCEEDED`` expected).
    :ivar node_alive: True when the node still ran at the end.
    :ivar log: the node's log (for a failure report).
    :ivar problems: what went wrong outside the calls (no service, the node died...).
    """

    calls: list[Call]
    wall_time_s: float = 0.0
    inputs_published: int = 0
    idle: tuple[int, int] = (0, 0)
    final: str = ''
    node_alive: bool = False
    log: str = ''
    problems: list[str] = field(default_factory=list)

    @property
    def answered(self) -> list[Call]:
        """The calls answered in time."""
        return [call for call in self.calls if call.latency_s is not None]

    @property
    def hung(self) -> list[Call]:
        """The calls not answered within their bound."""
        return [call for call in self.calls if call.latency_s is None]

    @property
    def unclear(self) -> list[Call]:
        """Answered failures without a reason the caller could read."""
        return [call for call in self.answered
                if call.outcome != 'SUCCEEDED' and (call.outcome == 'UNKNOWN' or not call.reason)]

    def window(self, first: bool) -> list[Call]:
        """Return the first or last hundred answered calls (halves when fewer than 200)."""
        answered = sorted(self.answered, key=lambda call: call.index)
        size = min(100, max(1, len(answered) // 2))
        return answered[:size] if first else answered[-size:]

    def ok(self) -> bool:
        """Tell whether every call was answered clearly and the node served a final request."""
        return (not self.hung and not self.unclear and self.final == 'SUCCEEDED'
                and self.node_alive and not self.problems)

    def summary(self) -> str:
        """Describe the run in a few lines (times in s, memory in MB)."""
        latencies = np.array([call.latency_s for call in self.answered])
        lines = [f'calls: {len(self.answered)}/{len(self.calls)} answered, '
                 f'{len(self.hung)} hung, {len(self.unclear)} without a clear reason; '
                 f'{self.inputs_published} target/obstacle messages published; '
                 f'wall time {self.wall_time_s:.1f} s']
        outcomes = Counter(call.outcome for call in self.answered)
        lines.append('outcomes: ' + ', '.join(f'{name} {count}'
                                              for name, count in outcomes.most_common()))
        if len(latencies):
            p50, p90, p99 = np.percentile(latencies, [50, 90, 99])
            lines.append(f'latency (s): p50 {p50:.3f}, p90 {p90:.3f}, p99 {p99:.3f}, '
                         f'max {latencies.max():.3f}')
            for kind in ('plan', 'plan_latest'):
                some = np.array([c.latency_s for c in self.answered if c.kind == kind])
                if len(some):
                    lines.append(f'  {kind}: {len(some)} calls, p50 {np.median(some):.3f}, '
                                 f'p90 {np.percentile(some, 90):.3f}, max {some.max():.3f}')
        lines.append(f'node idle before the load: RSS {self.idle[0] / 1024:.1f} MB, '
                     f'{self.idle[1]} threads')
        for name, first in (('first', True), ('last', False)):
            calls = self.window(first)
            if calls:
                rss = np.array([call.rss_kb for call in calls]) / 1024
                threads = np.array([call.threads for call in calls])
                lines.append(f'node over the {name} {len(calls)} calls (#{calls[0].index + 1}-'
                             f'#{calls[-1].index + 1}): RSS {rss.min():.1f}-{rss.max():.1f} MB '
                             f'(median {np.median(rss):.1f}), threads {threads.min()}-'
                             f'{threads.max()}')
        lines.append(f'final request (the paper\'s case): {self.final or "not run"}; node '
                     f'{"alive" if self.node_alive else "NOT RUNNING"}')
        lines.extend(f'problem: {problem}' for problem in self.problems)
        return '\n'.join(lines)
