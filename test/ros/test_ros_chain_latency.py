"""
The short version of ``benchmarks.chain_latency``: a Panda node process answers the requests.

Tiny settings (a warm-up and two counted requests); what is asserted is what the benchmark
must produce: every request answered SUCCEEDED with a trajectory of the seven joints, a
planning time and a round trip that holds it (the client's round trip contains the node's plan),
and the printed medians. No wall-clock threshold.
"""

from __future__ import annotations

from pathlib import Path

from benchmarks.chain_latency import measure_latency


def test_the_latency_benchmark_reports_every_request(tmp_path: Path) -> None:
    report = measure_latency(requests=2, warm_up=1, log_dir=tmp_path)
    assert report.ok(), report.summary() + '\n' + report.log[-3000:]
    assert report.outcomes == ['SUCCEEDED', 'SUCCEEDED']
    assert len(report.round_trips) == len(report.planning_times) == len(report.points) == 2
    assert all(points > 2 for points in report.points)  # a timed trajectory, not its ends
    assert all(t > 0.0 for t in report.planning_times)
    assert all(overhead >= 0.0 for overhead in report.overheads)
    summary = report.summary()
    assert 'round trip - planning_time  median' in summary and 'trajectory points: ' in summary
