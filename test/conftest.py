"""
What every test shares: the ``ros`` marker, and test/ros collected only where ROS can run.

No ROS here: this file imports neither rclpy nor a message package nor any module of
:mod:`trajga_ros.ros`, so that ``pytest -m "not ros"`` runs where rclpy cannot be imported (and
with it blocked: ``pytest -p support.no_ros -m "not ros"``, the first half of ``make test``).
The ROS tests live under ``test/ros``, whose conftest holds their fixtures and gives each of them
the ``ros`` marker. Where rclpy cannot be imported, ``test/ros`` is not collected when the
marker expression leaves the ``ros`` tests out; when it would select them, the run stops with
a usage error that says why, rather than passing without them.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

from _pytest.mark.expression import Expression
import pytest

ROS_TESTS = Path(__file__).parent / 'ros'


def ros_importable() -> bool:
    """Tell whether rclpy can be imported here (False when missing or blocked), unimported."""
    try:
        return importlib.util.find_spec('rclpy') is not None
    except (ImportError, ValueError):
        return False


def selects_ros(config: pytest.Config) -> bool:
    """Tell whether the ``-m`` expression selects a test that has the ``ros`` marker only."""
    markexpr = config.getoption('markexpr', '') or ''
    if not markexpr.strip():
        return True
    return Expression.compile(markexpr).evaluate(lambda name, **_: name == 'ros')


def collects_ros(config: pytest.Config) -> bool:
    """Tell whether the paths asked for (default: testpaths) contain tests under test/ros."""
    ros = ROS_TESTS.resolve()
    for arg in config.args or [str(config.rootpath / 'test')]:
        path = (config.invocation_params.dir / arg.split('::')[0]).resolve()
        if path == ros or ros in path.parents or path in ros.parents:
            return True
    return False


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line('markers', 'ros: needs rclpy and the interfaces (under test/ros)')
    if not ros_importable() and selects_ros(config) and collects_ros(config):
        raise pytest.UsageError(
            'rclpy cannot be imported, so the ROS tests (test/ros) cannot run: run the others '
            'with pytest -m "not ros", or use the venv that make venv builds')


def pytest_ignore_collect(collection_path: Path, config: pytest.Config) -> bool | None:
    """Leave test/ros uncollected where rclpy cannot be imported (its conftest needs it)."""
    if collection_path == ROS_TESTS and not ros_importable():
        return True
    return None
