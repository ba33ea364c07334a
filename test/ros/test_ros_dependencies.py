"""
A node refuses to start, with one line, when a package it needs at run time is missing.

The missing package is simulated: ``importlib.util.find_spec`` patched in this process, or, in
a child process, ``sys.modules[name] = None`` (set by a ``sitecustomize`` module on the child's
``PYTHONPATH``, so that the installed console script itself is what runs).
"""

from __future__ import annotations

import importlib.util
import io
import os
from pathlib import Path
import subprocess
import sys
from typing import Any

import pytest
from trajga_ros.ros import dependencies
from trajga_ros.ros.fake_arm.fake_arm_node import FakeArmNode
from trajga_ros.ros.planner.planner_node import PlannerNode
from trajga_ros.ros.support.node_support import program_of, spin_node

pytestmark = pytest.mark.timeout(120)

BIN = Path(sys.executable).parent


def without(monkeypatch: pytest.MonkeyPatch, *missing: str) -> None:
    """Make ``find_spec`` find nothing for the ``missing`` top-level packages."""
    real = importlib.util.find_spec

    def find_spec(name: str, *args: Any, **kwargs: Any) -> Any:
        return None if name in missing else real(name, *args, **kwargs)
    monkeypatch.setattr(importlib.util, 'find_spec', find_spec)


def test_every_package_the_nodes_need_is_here() -> None:
    """The check itself must pass in this venv, or no node would start."""
    for program, modules in dependencies.NODE_REQUIREMENTS.items():
        assert dependencies.missing_package(('rclpy', *modules)) is None, program
    assert set(dependencies.NODE_REQUIREMENTS['planner_node']) \
        >= {'numpy', 'scipy', 'yaml', 'trajga_interfaces'}
    assert 'scipy' not in dependencies.NODE_REQUIREMENTS['fake_arm_node']


@pytest.mark.parametrize('module, line', [
    ('scipy', 'planner_node: missing Python package scipy (pip install scipy)'),
    ('yaml', 'planner_node: missing Python package yaml (pip install pyyaml)'),
    ('trajga_interfaces', 'planner_node: missing Python package trajga_interfaces (make venv, '
                          'or colcon build --base-paths src src/trajga_ros/trajga_interfaces '
                          'and source install/setup.bash)'),
])
def test_the_first_missing_package_is_named_with_how_to_install_it(
        monkeypatch: pytest.MonkeyPatch, module: str, line: str) -> None:
    without(monkeypatch, module)
    stream = io.StringIO()
    assert dependencies.check('planner_node', stream=stream) == 1
    assert stream.getvalue() == line + '\n'


def test_nothing_is_printed_when_everything_is_there() -> None:
    stream = io.StringIO()
    assert dependencies.check('planner_node', stream=stream) == 0
    assert stream.getvalue() == ''


def test_a_package_that_cannot_even_be_looked_up_counts_as_missing(
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, 'trajga_no_such_parent', None)
    assert dependencies.missing_package(['numpy', 'trajga_no_such_parent.child']) \
        == 'trajga_no_such_parent.child'


def test_spin_node_refuses_before_the_node_is_built(monkeypatch: pytest.MonkeyPatch,
                                                    capsys: pytest.CaptureFixture[str]) -> None:
    without(monkeypatch, 'scipy')
    built = []

    def make_node() -> Any:
        built.append(True)
        raise AssertionError('the node must not be built')
    make_node.__module__ = PlannerNode.__module__
    assert program_of(make_node) == 'planner_node'
    assert spin_node(make_node, ['planner_node']) == 1
    assert not built
    captured = capsys.readouterr()
    assert captured.err == 'planner_node: missing Python package scipy (pip install scipy)\n'
    assert captured.out == ''
    # The fake arm does not need scipy; its own packages are checked.
    assert program_of(FakeArmNode) == 'fake_arm_node'
    without(monkeypatch, 'scipy', 'numpy')
    assert spin_node(make_node, ['fake_arm_node'], requires=['numpy']) == 1
    assert 'missing Python package numpy' in capsys.readouterr().err


def run_without(tmp_path: Path, missing: str, command: list[str]) -> subprocess.CompletedProcess:
    """Run ``command`` in a child process where ``import missing`` finds nothing."""
    site = tmp_path / 'site'
    site.mkdir(exist_ok=True)
    (site / 'sitecustomize.py').write_text(
        f'import sys\nsys.modules[{missing!r}] = None  # simulated: not installed\n')
    env = {**os.environ, 'PYTHONPATH': os.pathsep.join(
        [str(site), *filter(None, [os.environ.get('PYTHONPATH')])])}
    return subprocess.run(command, env=env, capture_output=True, text=True, timeout=60,
                          stdin=subprocess.DEVNULL)


def test_the_planner_executable_without_scipy_exits_1_with_one_line(tmp_path: Path) -> None:
    done = run_without(tmp_path, 'scipy', [str(BIN / 'planner_node'), '--ros-args',
                                           '-r', '__ns:=/no_scipy'])
    assert done.returncode == 1, done
    assert done.stdout == ''
    assert done.stderr == 'planner_node: missing Python package scipy (pip install scipy)\n'


def test_the_planner_executable_without_its_interfaces_exits_1_with_one_line(
        tmp_path: Path) -> None:
    """trajga_interfaces is imported with the node's module: the entry point checks first."""
    done = run_without(tmp_path, 'trajga_interfaces', [
        sys.executable, '-c', 'import sys; from trajga_ros.ros.dependencies import '
                              'planner_node; sys.exit(planner_node())'])
    assert done.returncode == 1, done
    assert done.stderr.splitlines() == [dependencies.missing_message('planner_node',
                                                                     'trajga_interfaces')]


def test_the_entry_point_names_numpy_before_anything_imports_it(tmp_path: Path) -> None:
    done = run_without(tmp_path, 'numpy', [
        sys.executable, '-c', 'import sys; from trajga_ros.ros.dependencies import '
                              'fake_arm_node; sys.exit(fake_arm_node())'])
    assert done.returncode == 1, done
    assert done.stderr == 'fake_arm_node: missing Python package numpy (pip install numpy)\n'
