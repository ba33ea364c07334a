"""
The short version of ``benchmarks.cloud_load``: goals planned while a small cloud streams in.

Tiny settings (2,000 points at 10 Hz, two goals without the cloud and three with it); asserted
is what the benchmark must produce: every goal answered SUCCEEDED (the scene's wall, floor and
table are clear of the goals' motions), the node's VmRSS at every moment, clouds published and
seen by the probe process, and the node's picture of the last goal with the cloud's obstacles
in it (the cloud reached the node's scene). No wall-clock threshold, no rate asserted.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from benchmarks.cloud_load import run_cloud_load
from benchmarks.cloud_stream import cloud_bytes


def test_cloud_bytes_are_x_y_z_float32_with_padding() -> None:
    points = np.array([[1.0, 2.0, 3.0], [np.nan, 0.5, -0.25]])
    records = np.frombuffer(cloud_bytes(points), dtype='<f4').reshape(2, 4)
    np.testing.assert_array_equal(records[:, :3], points.astype('<f4'))
    assert len(cloud_bytes(points)) == 16 * 2


def test_the_cloud_load_benchmark_reports_every_goal(tmp_path: Path) -> None:
    report = run_cloud_load(points=2000, rate=10.0, goal_count=3, baseline=2, variants=1,
                            log_dir=tmp_path)
    assert report.ok(), report.summary() + '\n' + report.log[-3000:]
    assert report.baseline.outcomes == ['SUCCEEDED'] * 2
    assert report.loaded.outcomes == ['SUCCEEDED'] * 3
    assert len(report.loaded.planning_times) == len(report.loaded.round_trips) == 3
    assert list(report.rss_kb) == ['idle', 'after baseline', 'start', 'middle', 'end']
    assert all(kb > 0 for kb in report.rss_kb.values())
    assert report.published >= 1 and report.delivered['count'] >= 1
    assert report.scene_markers is not None
    assert report.scene_markers.get('boxes', 0) + report.scene_markers.get('cloud', 0) > 0, \
        report.scene_markers
    assert 'planning_time median with / without the cloud' in report.summary()
