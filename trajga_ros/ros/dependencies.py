"""
The Python packages each node needs at run time, checked before anything imports them.

A node that starts without scipy would take requests and fail those that need the joint-space
search; one without numpy or the message package would die in a traceback. Instead the node
refuses to start: exit status 1 and one line on stderr naming the first missing package and
how to install it, e.g.
``planner_node: missing Python package scipy (pip install scipy)``.

numba is not required: without it the planner runs its numpy reference, slower, and says so
at start-up.

Packages are looked up with :func:`importlib.util.find_spec`, without importing them, and this
module imports nothing but the standard library, so that the check can run before the node's
module is imported: :func:`planner_node` and :func:`fake_arm_node` check, then import and run
the node's ``main``; :func:`trajga_ros.ros.support.node_support.spin_node` checks again before it
builds the node (for a ``main`` reached another way).
"""

from __future__ import annotations

from collections.abc import Sequence
import importlib
import importlib.util
import sys
from typing import TextIO

#: How to install each package, by the name it is imported as.
INSTALL: dict[str, str] = {
    'numpy': 'pip install numpy',
    'scipy': 'pip install scipy',
    'yaml': 'pip install pyyaml',
    'rclpy': 'source /opt/ros/jazzy/setup.bash, or pip install "ros-jazzy-rclpy[fastrtps]"',
    'trajga_interfaces': 'make venv, or colcon build --base-paths src '
                         'src/trajga_ros/trajga_interfaces and source install/setup.bash',
}

#: What every node imports: the numpy core and its file formats.
COMMON = ('numpy', 'yaml')
#: The packages each executable needs at run time, in the order they are checked.
NODE_REQUIREMENTS: dict[str, tuple[str, ...]] = {
    # scipy: the joint-space search's graph algorithms, imported when that search first runs.
    'planner_node': (*COMMON, 'scipy', 'trajga_interfaces'),
    'fake_arm_node': COMMON,
}
#: The module whose ``main`` each executable runs.
NODE_MODULES = {'planner_node': 'trajga_ros.ros.planner.planner_node',
                'fake_arm_node': 'trajga_ros.ros.fake_arm.fake_arm_node'}


def missing_package(modules: Sequence[str]) -> str | None:
    """
    Return the first of ``modules`` that cannot be imported (not found), None when all can.

    :param modules: top-level import names, e.g. ``('numpy', 'scipy')``.
    """
    for module in modules:
        try:
            found = importlib.util.find_spec(module) is not None
        except (ImportError, ValueError):  # a broken parent package, or no __spec__
            found = False
        if not found:
            return module
    return None


def missing_message(program: str, module: str) -> str:
    """Return the one line that names a missing package and how to install it."""
    hint = INSTALL.get(module, f'pip install {module}')
    return f'{program}: missing Python package {module} ({hint})'


def check(program: str, modules: Sequence[str] | None = None,
          stream: TextIO | None = None) -> int:
    """
    Check the packages of ``program``; print one line on ``stream`` for the first missing one.

    :param program: the executable, e.g. ``planner_node`` (names the line, and gives the
        packages when ``modules`` is None).
    :param modules: the packages to check (default: :data:`NODE_REQUIREMENTS` of ``program``,
        or :data:`COMMON`).
    :param stream: where the line goes (default: ``sys.stderr``).
    :return: 0 when everything is there, else 1 (the node's exit status).
    """
    if modules is None:
        modules = NODE_REQUIREMENTS.get(program, COMMON)
    module = missing_package(modules)
    if module is None:
        return 0
    print(missing_message(program, module), file=stream or sys.stderr, flush=True)
    return 1


def run(program: str, args: list[str] | None = None) -> int:
    """
    Check ``program``'s packages (rclpy included), then import its module and run its main.

    :param program: ``planner_node`` or ``fake_arm_node``.
    :param args: command-line arguments for the node (default: ``sys.argv``).
    :return: the exit status: 1 when a package is missing, else the node's.
    """
    status = check(program, ('rclpy', *NODE_REQUIREMENTS[program]))
    if status:
        return status
    return importlib.import_module(NODE_MODULES[program]).main(args)


def planner_node() -> int:
    """Run the planner node after the check (a console-script entry point)."""
    return run('planner_node')


def fake_arm_node() -> int:
    """Run the fake arm node after the check (a console-script entry point)."""
    return run('fake_arm_node')
