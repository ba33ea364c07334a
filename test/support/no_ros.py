"""
A pytest plugin that makes ROS unimportable: ``pytest -p support.no_ros -m "not ros"``.

The first half of ``make test`` runs with it, so that a test outside ``test/ros`` that imports
rclpy, a ROS message package or ``trajga_interfaces`` (directly or through a module of
:mod:`trajga_ros.ros`) fails at once with an ImportError that says so, instead of passing only
because the ROS venv happens to be there. Every package named in :data:`BLOCKED` (and each of
its submodules) is refused by a finder put first on ``sys.meta_path`` when the plugin loads,
before any test module is imported; ``test/conftest.py`` then leaves ``test/ros`` uncollected.
"""

from __future__ import annotations

from collections.abc import Sequence
import importlib.abc
import sys
from types import ModuleType

#: The top-level packages of rclpy and of the messages and interfaces the ROS shell imports.
BLOCKED = frozenset({
    'action_msgs', 'builtin_interfaces', 'diagnostic_msgs', 'geometry_msgs', 'nav_msgs',
    'rcl_interfaces', 'rclpy', 'rosidl_parser', 'rosidl_runtime_py', 'rpyutils',
    'sensor_msgs', 'std_msgs', 'std_srvs', 'trajectory_msgs', 'trajga_interfaces',
    'unique_identifier_msgs', 'visualization_msgs',
})


class RosBlocker(importlib.abc.MetaPathFinder):
    """Refuse to find any module of :data:`BLOCKED` (the first finder asked)."""

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: ModuleType | None = None) -> None:
        """Raise ModuleNotFoundError for a blocked package; otherwise let other finders look."""
        if fullname.partition('.')[0] in BLOCKED:
            raise ModuleNotFoundError(
                f'{fullname} is blocked: this is the ROS-free test run (pytest -p support.no_ros);'
                ' a test that needs ROS belongs under test/ros', name=fullname)
        return None


def blocked() -> bool:
    """Tell whether the blocker is installed in this process."""
    return any(isinstance(finder, RosBlocker) for finder in sys.meta_path)


def _install() -> None:
    loaded = sorted(name for name in sys.modules if name.partition('.')[0] in BLOCKED)
    if loaded:
        raise RuntimeError(f'ROS was imported before the blocker was installed: {loaded[:5]}')
    if not blocked():
        sys.meta_path.insert(0, RosBlocker())


_install()
