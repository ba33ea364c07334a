"""
The package's layers: imports point down, never in a circle, ROS only under trajga_ros/ros.

Every ``import`` and ``from ... import`` of every module under ``trajga_ros/`` counts: at module
level, inside functions, under ``if TYPE_CHECKING:``, relative ones resolved against the
importing module. Nothing is imported; the source is read with :mod:`ast`.

The layers, lowest first (a subpackage may import those before it, never one after it):

``fast``
    the compiled kernels over plain arrays (numba) and what they share with the numpy
    reference (:mod:`trajga_ros.fast.interface`); nothing else of trajga_ros.
``core``
    the generic numpy mathematics of n joints: Hermite paths, the objective, the time
    parameterisation (which runs ``fast``'s kernel), validation, outcomes.
``robot``
    the robot seam (:class:`trajga_ros.robot.Robot`, obstacles) and its implementations: the
    paper's planar two-link arm (``robot/two_link``) and serial chains (``robot/chain``).
``ga``
    the genetic algorithm, blind to arms (its compiled loop is ``fast``'s).
``planning``
    the planner: problem, path model, attempts, memetic polish, joint-space search, proof,
    the kernels' warm-up.
``control``
    controller mathematics without ROS (playback curves, stops, execution geometry).
``io``
    scenario files, URDF reading, JSON and text output, exit codes.
``viz``
    figures (matplotlib).
``ros``
    the ROS 2 nodes and clients (the only place rclpy and the message packages are imported).
``cli``
    the ``trajga`` command line; its ``request`` and ``demo`` commands run ``ros`` clients.

Modules directly in ``trajga_ros/`` (``trajga_ros/__init__.py``) belong to no layer and may
import nothing of the package. A subpackage that is not in :data:`LAYERS` fails the test: place
it. Besides the order, the graph of subpackages inside a layer (``ros/node`` and
``ros/request``, say) has no cycle, no two modules anywhere in the package import each other,
and the modules form no cycle either.
"""

from __future__ import annotations

import ast
from collections import defaultdict
import functools
from pathlib import Path

import pytest

PACKAGE = 'trajga_ros'
ROOT = Path(__file__).resolve().parents[1] / PACKAGE
#: Lowest first: see the module docstring.
LAYERS = ('fast', 'core', 'robot', 'ga', 'planning', 'control', 'io', 'viz', 'ros', 'cli')
#: Imported only by modules under trajga_ros/ros/: rclpy, the interfaces, the message packages
#: (any ``*_msgs``, ``*_srvs``, ``*_interfaces``) and ROS launch. (``ament_index_python``, which
#: finds the installed share directory and is plain Python, may be used by ``io``.)
ROS_ONLY = ('rclpy', 'rosidl_runtime_py', 'rosidl_parser', 'launch', 'launch_ros',
            'builtin_interfaces', 'std_srvs', 'tf2_ros', 'message_filters', 'rosbag2_py')
ROS_SUFFIXES = ('_msgs', '_srvs', '_interfaces')


def module_name(path: Path) -> str:
    """Name the module of a source file (``trajga_ros/ga/__init__.py`` -> ``trajga_ros.ga``)."""
    parts = list(path.relative_to(ROOT.parent).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


def imported_names(source: str, name: str, is_package: bool,
                   modules: frozenset[str] = frozenset()) -> list[tuple[str, int]]:
    """
    Every module an import in a module's ``source`` names, with its line, relative resolved.

    :param name: the module's name (``trajga_ros.ga.engine``); ``is_package``: an ``__init__``.

    ``import a.b`` names ``a.b``; ``from a.b import c`` names ``a.b.c`` when that is one of
    ``modules`` (a submodule), else ``a.b`` (a name defined there). The packages above a module
    (``a`` for ``a.b``) are not named: Python runs their ``__init__`` first in any case.
    """
    tree = ast.parse(source, name)
    package = name if is_package else name.rpartition('.')[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(alias.name, node.lineno) for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split('.')
                base = base[:len(base) - (node.level - 1)]
                origin = '.'.join(base + ([node.module] if node.module else []))
            else:
                origin = node.module or ''
            for alias in node.names:
                submodule = f'{origin}.{alias.name}'
                found.append((submodule if submodule in modules else origin, node.lineno))
    return found


@functools.lru_cache(maxsize=1)
def package_modules() -> dict[str, Path]:
    """Every module of the package by name."""
    return {module_name(path): path for path in sorted(ROOT.rglob('*.py'))}


@functools.lru_cache(maxsize=1)
def module_graph() -> dict[str, dict[str, int]]:
    """Map every module to the package's modules it imports (to the first line that does)."""
    modules = package_modules()
    names = frozenset(modules)
    graph: dict[str, dict[str, int]] = {}
    for name, path in modules.items():
        edges: dict[str, int] = {}
        for target, line in imported_names(path.read_text(), name, path.name == '__init__.py',
                                           names):
            while target and target not in modules:
                target = target.rpartition('.')[0]
            if target and target != name and target.startswith(PACKAGE + '.'):
                edges.setdefault(target, line)
        graph[name] = edges
    return graph


def package_of(module: str) -> tuple[str, ...]:
    """Name the folder a module lives in, below trajga_ros (``('ros', 'node')``; top: ``()``)."""
    modules = package_modules()
    parts = tuple(module.split('.')[1:])
    path = modules[module]
    return parts if path.name == '__init__.py' else parts[:-1]


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """Return one cycle of a directed graph (its nodes, the first repeated last), or None."""
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for other in sorted(graph.get(node, ())):
            if state.get(other) == 1:
                return stack[stack.index(other):] + [other]
            if other not in state:
                cycle = visit(other)
                if cycle:
                    return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state:
            cycle = visit(node)
            if cycle:
                return cycle
    return None


def edges_between(graph: dict[str, dict[str, int]], depth: int) -> dict[str, dict[str, str]]:
    """
    Subpackage -> subpackage it imports -> one import that does (``module:line imports ...``).

    The subpackages ``depth`` folders below trajga_ros (``ros/node`` at depth 2); a module
    counts for the subpackage it lies in, at any depth below; modules higher up (directly in
    ``ros/`` at depth 2) belong to none at that depth.
    """
    edges: dict[str, dict[str, str]] = defaultdict(dict)
    for module, targets in graph.items():
        source = package_of(module)
        for target, line in targets.items():
            other = package_of(target)
            if len(source) >= depth and len(other) >= depth \
                    and source[:depth] != other[:depth]:
                edges['/'.join(source[:depth])].setdefault(
                    '/'.join(other[:depth]), f'{module}:{line} imports {target}')
    return edges


def test_the_walk_sees_every_import_and_resolves_relative_ones():
    source = ('from typing import TYPE_CHECKING\n'
              'if TYPE_CHECKING:\n    from trajga_ros.ga import GAResult\n'
              'def f():\n    import trajga_ros.planning.model\n'
              'class C:\n    def g(self):\n        from . import cache\n'
              '        from ..core.hermite import sample_path\n')
    modules = frozenset({'trajga_ros.ga.cache', 'trajga_ros.core.hermite'})
    names = [name for name, _ in imported_names(source, 'trajga_ros.ga.engine', False, modules)]
    assert names == ['typing', 'trajga_ros.ga', 'trajga_ros.planning.model',
                     'trajga_ros.ga.cache', 'trajga_ros.core.hermite']
    assert find_cycle({'a': {'b'}, 'b': {'c'}, 'c': {'a'}}) == ['a', 'b', 'c', 'a']
    assert find_cycle({'a': {'b'}, 'b': {'c'}}) is None


def test_relative_imports_are_resolved():
    graph = module_graph()
    # Every module of the package is a node, and the walk found the package's own imports.
    assert len(graph) > 50
    assert 'trajga_ros.ga.engine' in graph['trajga_ros.ga']


def test_every_subpackage_has_a_layer():
    unplaced = sorted({package_of(module)[0] for module in package_modules()
                       if package_of(module)} - set(LAYERS))
    assert not unplaced, f'subpackages in no layer (add them to LAYERS, in order): {unplaced}'


def test_imports_point_down_the_layers():
    graph = module_graph()
    rank = {layer: i for i, layer in enumerate(LAYERS)}
    upward = []
    for source, targets in sorted(edges_between(graph, 1).items()):
        for target, where in sorted(targets.items()):
            if source in rank and target in rank and rank[target] > rank[source]:
                upward.append(f'{source} -> {target} ({where})')
    top = [f'{module}:{line} imports {target}' for module, targets in graph.items()
           if not package_of(module) for target, line in targets.items()]
    assert not upward, 'imports up the layers ' + ' > '.join(LAYERS) + ':\n' + '\n'.join(upward)
    assert not top, f'trajga_ros/__init__.py imports the package: {top}'


@pytest.mark.parametrize('depth', [1, 2, 3])
def test_no_cycle_between_subpackages(depth):
    """Between trajga_ros/X (depth 1), trajga_ros/X/Y (2), trajga_ros/X/Y/Z (3)."""
    edges = edges_between(module_graph(), depth)
    cycle = find_cycle({source: set(targets) for source, targets in edges.items()})
    if cycle:
        steps = [edges[a][b] for a, b in zip(cycle, cycle[1:])]
        pytest.fail('import cycle between subpackages ' + ' -> '.join(cycle) + ':\n'
                    + '\n'.join(steps))


def test_no_cycle_between_modules():
    """Not even through imports inside functions (the rule of the house, STYLE)."""
    graph = module_graph()
    cycle = find_cycle({module: set(targets) for module, targets in graph.items()})
    if cycle:
        pytest.fail('import cycle between modules ' + ' -> '.join(
            f'{a} (line {graph[a][b]})' for a, b in zip(cycle, cycle[1:])) + f' -> {cycle[-1]}')


def test_no_two_modules_import_each_other():
    graph = module_graph()
    pairs = sorted({tuple(sorted((a, b))) for a, targets in graph.items() for b in targets
                    if a in graph.get(b, {})})
    assert not pairs, 'modules importing each other: ' + ', '.join(
        f'{a} <-> {b} (lines {graph[a][b]}, {graph[b][a]})' for a, b in pairs)


def test_the_ros_check_sees_message_packages():
    source = 'import rclpy\nfrom trajga_interfaces.action import PlanTrajectory\n' \
             'from geometry_msgs.msg import Pose\nfrom std_srvs.srv import Trigger\n'
    tops = {name.split('.')[0] for name, _ in imported_names(source, 'trajga_ros.io.x', False)}
    assert all(top in ROS_ONLY or top.endswith(ROS_SUFFIXES) for top in tops)


def test_ros_is_imported_only_under_trajga_ros_ros():
    outside = []
    for name, path in package_modules().items():
        if name == f'{PACKAGE}.ros' or name.startswith(f'{PACKAGE}.ros.'):
            continue
        for target, line in imported_names(path.read_text(), name, path.name == '__init__.py'):
            top = target.split('.')[0]
            if top in ROS_ONLY or top.endswith(ROS_SUFFIXES):
                outside.append(f'{name}:{line} imports {target}')
    assert not outside, 'ROS imported outside trajga_ros/ros: ' + ', '.join(sorted(set(outside)))
