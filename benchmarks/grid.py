"""
The C-space grid optimum: Dijkstra on a joint grid with the weighted-L1 cost ``T``.

The search is the planner's own (:func:`trajga_ros.planning.cspace.search`, one implementation
for both): the joint box of the limits is cut into cells of about ``resolution`` (deg); nodes
are the cell corners, edges join 4-neighbours. An edge is kept when
:func:`~trajga_ros.robot.two_link.collision.interval_safety_axis_first` certifies the straight
motion between them with margin 0 (the exact model: both links, the clearance, continuously). The
start and the target, which are generally not nodes, are joined to the corners of their cells
by certified straight segments. Dijkstra (:func:`scipy.sparse.csgraph.dijkstra`) gives the
cheapest certified path.

**Why 4 neighbours suffice.** ``T = mu |dq1| + (1 - mu) |dq2|`` summed along the path is an L1
length. Every monotone staircase between two nodes has exactly the L1 length of the straight
segment between them, so 4-connectivity loses nothing to diagonal or any-angle moves (unlike a
Euclidean metric, where a staircase is up to sqrt(2) too long): the grid optimum differs from the
continuous one only where the grid cannot follow the free space, i.e. next to each obstacle curve
the path skirts, by about a cell's cost per contact (on the paper's cases: within 0.2 deg of
an independent fine measurement at 0.25 deg, 0.7 deg at 0.5 deg, 1.7 deg at 1 deg). It is a
certified path, so an upper bound on the continuous optimum under this model that converges to
it as the cells shrink; a planner can beat it by a few tenths of a degree, which is why
``T / T_opt`` can dip just below 1. ``config/optima.yaml`` caches the values of the cases of
``trajga bench`` (:mod:`benchmarks.optima`).

**No path.** When Dijkstra finds no path the scene has none at this resolution, which is no
proof. For the benchmark's must-fail scenes the proof is an argument independent of the grid
(:mod:`benchmarks.scenes`), and the planner's optimistic model
(:mod:`trajga_ros.planning.proof`) proves them too.

Results are cached on disk (``benchmarks/results/grid_cache.json``), keyed by a hash of
everything that determines them, so that reruns skip the second or two each scene takes.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
import hashlib
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray
from trajga_ros.planning import cspace

from benchmarks.model import path_cost, Task, verify_path
from benchmarks.polyline import merge_collinear, polyline_duration

FloatArray = NDArray[np.float64]

#: The grid of the full benchmark (deg).
FINE_RESOLUTION_DEG = 0.25
#: Changes to this module that change results bump this, invalidating the cache.
_VERSION = 1


@dataclass(frozen=True)
class GridResult:
    """
    The grid optimum of one scene.

    :ivar solvable: True when a certified path was found.
    :ivar cost: its ``T`` (rad), inf when there is none.
    :ivar path: its corners (rad), shape ``(n, 2)``; empty when there is none.
    :ivar resolution_deg: the requested cell size (deg).
    :ivar nodes: grid nodes.
    :ivar edges: certified edges (of all 4-neighbour pairs).
    :ivar elapsed_s: wall time (s) of the computation (when cached: of the original one).
    :ivar cached: True when read from the cache.
    """

    solvable: bool
    cost: float
    path: FloatArray
    resolution_deg: float
    nodes: int
    edges: int
    elapsed_s: float
    cached: bool = False

    @property
    def cost_deg(self) -> float:
        """``T`` in degrees."""
        return math.degrees(self.cost)


def grid_optimum(task: Task, resolution_deg: float = FINE_RESOLUTION_DEG) -> GridResult:
    """
    Compute the cheapest certified 4-connected path on the joint grid.

    :param task: the scene (arm, limits, obstacles, clearance, mu, ends).
    :param resolution_deg: cell size (deg), > 0.
    :return: the optimum, or ``solvable = False`` when the ends are not connected.
    """
    if not resolution_deg > 0:
        raise ValueError(f'resolution_deg must be positive, got {resolution_deg}')
    problem = task.problem
    found = cspace.search(problem.arm, problem.scene, task.weights, task.q_start[None, :],
                          task.q_goal[None, :], math.radians(resolution_deg), 0.0)
    if not found.found:
        return GridResult(False, math.inf, np.zeros((0, 2)), resolution_deg, found.nodes,
                          found.edges, found.elapsed_s)
    path = merge_collinear(found.path)
    return GridResult(True, path_cost(problem, path), path, resolution_deg, found.nodes,
                      found.edges, found.elapsed_s)


def cache_key(task: Task, resolution_deg: float) -> str:
    """Hash everything the grid optimum of ``task`` depends on."""
    problem = task.problem
    data = {
        'version': _VERSION,
        'resolution_deg': resolution_deg,
        'link_lengths': problem.arm.link_lengths.tolist(),
        'joint_limits': problem.arm.joint_limits.tolist(),
        'elbow': problem.arm.elbow,
        'obstacles': problem.scene.obstacles.tolist(),
        'clearance': problem.scene.clearance,
        'mu': problem.mu,
        'q_start': task.q_start.tolist(),
        'q_goal': task.q_goal.tolist(),
    }
    text = json.dumps(data, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class GridSummary:
    """
    What the benchmark keeps of a grid optimum (the path itself is not cached: it is large).

    :ivar solvable: True when a certified path was found.
    :ivar cost: its ``T`` (rad), inf when there is none.
    :ivar resolution_deg: the cell size (deg).
    :ivar nodes: grid nodes.
    :ivar edges: certified edges.
    :ivar elapsed_s: wall time (s) of the computation (when cached: of the original one).
    :ivar duration_s: execution time (s) of the path stopping at every corner (nan: no path).
    :ivar corners: its corners (stops).
    :ivar verified: the independent checker's verdict on the path (False when there is none).
    :ivar cached: True when read from the cache.
    """

    solvable: bool
    cost: float
    resolution_deg: float
    nodes: int
    edges: int
    elapsed_s: float
    duration_s: float
    corners: int
    verified: bool
    cached: bool = False

    @property
    def cost_deg(self) -> float:
        """``T`` in degrees."""
        return math.degrees(self.cost)


def summarise(task: Task, result: GridResult) -> GridSummary:
    """Time-parameterise and verify a grid path (see :func:`grid_duration`)."""
    duration, corners = grid_duration(task, result)
    verified = result.solvable and verify_path(task, result.path)[0]
    return GridSummary(result.solvable, result.cost, result.resolution_deg, result.nodes,
                       result.edges, result.elapsed_s, duration, corners, verified)


class GridCache:
    """
    Grid optima on disk, keyed by :func:`cache_key`.

    :param path: the JSON file (created on :meth:`save`).
    """

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.entries: dict[str, dict[str, Any]] = {}
        if self.path.exists():
            self.entries = json.loads(self.path.read_text(encoding='utf-8'))

    def get(self, task: Task, resolution_deg: float) -> GridSummary:
        """Return the cached optimum, computing (and storing) it when missing."""
        key = cache_key(task, resolution_deg)
        entry = self.entries.get(key)
        if entry is not None:
            values = {name: entry[name] for name in GridSummary.__dataclass_fields__
                      if name != 'cached'}
            for name in ('cost', 'duration_s'):
                if values[name] is None:
                    values[name] = math.inf if name == 'cost' else math.nan
            return GridSummary(**values, cached=True)
        summary = summarise(task, grid_optimum(task, resolution_deg))
        entry = asdict(summary)
        entry.pop('cached')
        for name in ('cost', 'duration_s'):
            if not math.isfinite(entry[name]):
                entry[name] = None
        entry['scene'] = task.name
        self.entries[key] = entry
        return summary

    def save(self) -> None:
        """Write the cache: one line per entry, sorted by key, so that diffs stay readable."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        lines = [f'{json.dumps(key)}: {json.dumps(self.entries[key], sort_keys=True)}'
                 for key in sorted(self.entries)]
        self.path.write_text('{\n' + ',\n'.join(lines) + '\n}\n', encoding='utf-8')


def grid_duration(task: Task, result: GridResult) -> tuple[float, int]:
    """Compute the time (s) the grid path takes, stopping at every corner, and its corners."""
    if not result.solvable:
        return math.nan, 0
    return polyline_duration(result.path, task.problem.max_velocity,
                             task.problem.max_acceleration)
