"""
The joint space searched directly: a grid of configurations whose every edge is certified.

The box of the joint limits is cut into equal cells of at most ``resolution`` (rad) per joint;
nodes are the cell corners, edges join 4-neighbours and are kept when
:func:`~trajga_ros.robot.two_link.collision.interval_safety_axis_first` certifies the straight
motion between them (both links, the clearance plus a margin, continuously: the planner's own
certificate). Each start and target, generally not a node, is joined to the corners of its cell
by certified straight motions; Dijkstra (:func:`scipy.sparse.csgraph.dijkstra`) from all the
starts at once gives the cheapest certified path to any target.

**Why 4 neighbours suffice.** ``T = mu |dq1| + (1 - mu) |dq2|`` summed along a path is an L1
length: every monotone staircase between two nodes has exactly the ``T`` of the straight motion
between them, so diagonal or any-angle moves would gain nothing; the grid optimum differs from
the continuous one only where the grid cannot follow the free space (about a cell's cost per
obstacle the path skirts). A tie-break of ``1e-9`` times the plain L1 length keeps every edge's
cost positive when ``mu`` is 0 or 1 (Dijkstra reads an explicit zero as a missing edge).

**Pruning.** Nodes are taken in blocks of :data:`BLOCK` x :data:`BLOCK`: over a block's joint
box (half-widths ``a1``, ``a2``) no point of link 1 moves more than ``L1 a1`` from where it is
at the box's centre, and no point of link 2 more than ``L1 a1 + L2 (a1 + a2)``; an obstacle
farther than that plus the clearance and margin from a link at the centre cannot come near the
link anywhere in the box, so the block's edges are certified against it without a call. Only
the obstacles near a block are checked, which keeps 200 obstacles cheap; up to
:data:`FEW_OBSTACLES`, whole slabs of the grid are checked against all of them instead.

**Two joints.** This module is part of the paper's task-space planner for the planar two-link
arm (:mod:`trajga_ros.robot.two_link`): it assumes two joints and that arm's geometry.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import time
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros import fast
from trajga_ros.robot.two_link import certify
from trajga_ros.robot.two_link.collision import interval_safety_axis_first, link_distances, Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

FloatArray = NDArray[np.float64]

#: Nodes per side of a block of the pruning (see the module docstring).
BLOCK = 16
#: Up to this many obstacles, on a grid of at most :data:`SLAB_NODES` nodes, there is no
#: pruning: slabs of about that many nodes are certified against all of them at once (fewer,
#: larger numpy calls).
FEW_OBSTACLES = 8
SLAB_NODES = 1 << 14
#: Relative weight of the plain L1 length added to every edge's cost (the tie-break).
TIE_BREAK = 1e-9
#: Most (centre x obstacle) distances computed at once: bounds the memory to some 50 MB.
CHUNK = 1 << 21


@dataclass(frozen=True)
class GridPath:
    """
    The cheapest certified path of a joint grid, or the lack of one.

    :ivar found: True when a start and a target are joined.
    :ivar path: the nodes visited (rad), start first, shape ``(n, 2)``: consecutive ones are
        grid neighbours (or an end and a corner of its cell); empty when none was found.
    :ivar cost: ``T`` (rad) of the path with the weights given, inf when there is none.
    :ivar start: index of the start (among those given) the path leaves from, -1 if none.
    :ivar target: index of the target it reaches, -1 if none.
    :ivar steps: the cell sizes (rad) of joints 1 and 2.
    :ivar nodes: grid nodes.
    :ivar edges: certified grid edges.
    :ivar elapsed_s: wall time (s).
    """

    found: bool
    path: FloatArray
    cost: float
    start: int
    target: int
    steps: tuple[float, float]
    nodes: int
    edges: int
    elapsed_s: float


def grid_axes(limits: ArrayLike, resolution: float) -> list[FloatArray]:
    """
    Node coordinates of every joint: equal cells of at most ``resolution`` (rad) over its limits.

    :param limits: ``[[lower, upper], ...]`` (rad).
    :param resolution: the largest cell size (rad), > 0.
    """
    axes = []
    for lower, upper in np.asarray(limits, dtype=float):
        cells = max(1, math.ceil((upper - lower) / resolution - 1e-9))
        axes.append(np.linspace(lower, upper, cells + 1))
    return axes


def resolution_for(limits: ArrayLike, nodes: int) -> float:
    """Return the cell size (rad) that gives about ``nodes`` nodes over the joint limits."""
    spans = np.diff(np.asarray(limits, dtype=float), axis=1).ravel()
    return float(math.sqrt(np.prod(spans) / max(nodes, 4)))


def near_obstacles(arm: TwoLinkArm, obstacles: FloatArray, centres: FloatArray,
                    half: FloatArray, reach: float) -> NDArray[np.bool_]:
    """Tell, per box (centre, half-widths) and obstacle, whether a link may come within reach."""
    l1, l2 = arm.link_lengths
    moves = np.stack([l1 * half[:, 0], l1 * half[:, 0] + l2 * (half[:, 0] + half[:, 1])], axis=1)
    near = np.zeros((len(centres), len(obstacles)), dtype=bool)
    block = max(1, CHUNK // max(1, len(centres)))
    for first in range(0, len(obstacles), block):
        chosen = obstacles[first:first + block]
        distances = link_distances(centres, arm.link_lengths, chosen)     # (b, 2, o)
        near[:, first:first + block] = np.any(distances <= reach + moves[:, :, None], axis=1)
    return near


def certified_edges(arm: TwoLinkArm, scene: Scene, axes: list[FloatArray], margin: float,
                    should_stop: Callable[[], bool] | None = None, second_look: bool = True
                    ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]] | None:
    """
    Certify every edge of the grid: the straight motion between two neighbouring nodes.

    :param second_look: False certifies with square link ends only (quicker, more cautious).

    :return: ``(along joint 1, along joint 2)``: boolean arrays of shapes ``(n1 - 1, n2)`` and
        ``(n1, n2 - 1)``; None when ``should_stop`` asked to stop.
    """
    axis1, axis2 = axes
    n1, n2 = len(axis1), len(axis2)
    ok1 = np.ones((n1 - 1, n2), dtype=bool)
    ok2 = np.ones((n1, n2 - 1), dtype=bool)
    obstacles = scene.relevant_to(arm.outer_radius).obstacles
    if len(obstacles) == 0:
        return ok1, ok2
    if len(obstacles) <= FEW_OBSTACLES and n1 * n2 <= SLAB_NODES and fast.available():
        # A few obstacles, compiled: the whole grid in one call (the same certificate).
        return _certify_grid(arm, Scene(obstacles, scene.clearance), axis1, axis2, margin,
                             second_look)
    if len(obstacles) <= FEW_OBSTACLES and n1 * n2 <= SLAB_NODES:
        # A few obstacles: whole slabs of rows against all of them, a few calls in all.
        rows = max(1, SLAB_NODES // n2)
        tiles = [((i, 0), min(i + rows, n1), n2, slice(None)) for i in range(0, n1, rows)]
    else:
        lows = np.array([(i, j) for i in range(0, n1, BLOCK) for j in range(0, n2, BLOCK)])
        highs = np.minimum(lows + BLOCK, [n1 - 1, n2 - 1])
        low_q = np.stack([axis1[lows[:, 0]], axis2[lows[:, 1]]], axis=1)
        high_q = np.stack([axis1[highs[:, 0]], axis2[highs[:, 1]]], axis=1)
        near = near_obstacles(arm, obstacles, 0.5 * (low_q + high_q),
                              0.5 * (high_q - low_q), scene.clearance + margin)
        tiles = [((i, j), min(i + BLOCK, n1), min(j + BLOCK, n2), close)
                 for (i, j), close in zip(lows.tolist(), near) if close.any()]
    for count, ((i, j), i1, j1, chosen) in enumerate(tiles):
        if should_stop is not None and count % 64 == 0 and should_stop():
            return None
        local = Scene(obstacles[chosen], scene.clearance)
        if fast.available():
            # Compiled: the tile's nodes and the next row and column, its edges kept.
            ok = _certify_grid(arm, local, axis1[i:min(i1 + 1, n1)], axis2[j:min(j1 + 1, n2)],
                               margin, second_look)
            stop1, stop2 = min(i1, n1 - 1), min(j1, n2 - 1)
            ok1[i:stop1, j:j1] = ok[0][:stop1 - i, :j1 - j]
            ok2[i:i1, j:stop2] = ok[1][:i1 - i, :stop2 - j]
            continue
        q1, q2 = np.meshgrid(axis1[i:i1], axis2[j:j1], indexing='ij')
        stop = min(i1, n1 - 1)       # edges along joint 1 leave nodes i .. stop - 1
        if stop > i:
            a = np.stack([q1[:stop - i], q2[:stop - i]])
            b = np.stack([np.broadcast_to(axis1[i + 1:stop + 1, None], a[0].shape), a[1]])
            ok1[i:stop, j:j1] = certify_motions(np.stack([a, b], axis=-1), arm, local, margin,
                                                second_look)
        stop = min(j1, n2 - 1)
        if stop > j:
            a = np.stack([q1[:, :stop - j], q2[:, :stop - j]])
            b = np.stack([a[0], np.broadcast_to(axis2[None, j + 1:stop + 1], a[1].shape)])
            ok2[i:i1, j:stop] = certify_motions(np.stack([a, b], axis=-1), arm, local, margin,
                                                second_look)
    return ok1, ok2


def _certify_grid(arm: TwoLinkArm, scene: Scene, axis1: FloatArray, axis2: FloatArray,
                  margin: float, second_look: bool
                  ) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Certify every edge of the grid ``axis1 x axis2`` compiled (:mod:`~trajga_ros.fast`)."""
    from trajga_ros.fast import grid_kernel

    obstacles = np.ascontiguousarray(scene.obstacles, dtype=float).reshape(-1, 2)
    return grid_kernel.certify_grid(
        np.ascontiguousarray(axis1, dtype=float), np.ascontiguousarray(axis2, dtype=float),
        np.ascontiguousarray(arm.link_lengths, dtype=float), obstacles,
        np.ascontiguousarray(np.hypot(obstacles[:, 0], obstacles[:, 1])),
        float(scene.clearance), float(margin), bool(second_look))


def certify_motions(motions: FloatArray, arm: TwoLinkArm, scene: Scene, margin: float,
                    second_look: bool = True) -> NDArray[np.bool_]:
    """
    Certify straight joint motions (:func:`interval_safety_axis_first`, no halving).

    Compiled (:mod:`trajga_ros.fast`, the same certificate) when the kernels are available.

    :param motions: the motions' ends (rad), shape ``(2, ..., 2)``.
    :return: which are certified, shape ``(...)``.
    """
    if not fast.available():
        return interval_safety_axis_first(motions, arm.link_lengths, scene, margin,
                                          second_look=second_look)[..., 0]
    obstacles = np.ascontiguousarray(scene.obstacles, dtype=float).reshape(-1, 2)
    safe = fast.kernels().certify_paths(
        np.ascontiguousarray(motions.reshape(2, -1, 2), dtype=float),
        np.ascontiguousarray(arm.link_lengths, dtype=float), obstacles,
        np.ascontiguousarray(np.hypot(obstacles[:, 0], obstacles[:, 1])),
        float(scene.clearance), float(margin), 0, bool(second_look))
    return safe[:, 0].reshape(motions.shape[1:-1])


def search(arm: TwoLinkArm, scene: Scene, weights: ArrayLike, starts: ArrayLike,
           targets: ArrayLike, resolution: float, margin: float = 0.0, *,
           should_stop: Callable[[], bool] | None = None,
           second_look: bool = True) -> GridPath | None:
    """
    Find the cheapest certified grid path from any of ``starts`` to any of ``targets``.

    :param arm: the arm; the grid covers its joint limits.
    :param scene: the obstacles (m) and clearance (m).
    :param weights: joint weights of ``T``, ``(mu, 1 - mu)``.
    :param starts: start configurations (rad), shape ``(s, 2)``, inside the limits.
    :param targets: target configurations (rad), shape ``(t, 2)``, inside the limits.
    :param resolution: the largest cell size (rad).
    :param margin: extra distance (m) beyond the clearance every edge keeps.
    :param should_stop: polled while the edges are certified; True abandons the search.
    :param second_look: False certifies with square link ends only (see
        :func:`certified_edges`).
    :return: the path (``found`` False when the grid joins no start to a target), or None
        when stopped.
    """
    started = time.perf_counter()
    weights = np.asarray(weights, dtype=float)
    starts = np.atleast_2d(np.asarray(starts, dtype=float))
    targets = np.atleast_2d(np.asarray(targets, dtype=float))
    axes = grid_axes(arm.joint_limits, resolution)
    certified = certified_edges(arm, scene, axes, margin, should_stop, second_look)
    if certified is None:
        return None
    n1, n2 = len(axes[0]), len(axes[1])
    index = np.arange(n1 * n2).reshape(n1, n2)
    flat = np.stack(np.meshgrid(*axes, indexing='ij'), axis=-1).reshape(-1, 2)
    rows, cols, costs = [], [], []
    for ok, a, b in ((certified[0], index[:-1, :], index[1:, :]),
                     (certified[1], index[:, :-1], index[:, 1:])):
        rows.append(a[ok])
        cols.append(b[ok])
        costs.append(_edge_cost(flat[a[ok]], flat[b[ok]], weights))
    edges = int(sum(len(r) for r in rows))
    ends = np.concatenate([starts, targets])
    source, sink = n1 * n2 + len(ends), n1 * n2 + len(ends) + 1
    for k, q in enumerate(ends):
        corners = _cell_corners(axes, index, q)
        motion = np.stack([np.broadcast_to(q[:, None], (2, len(corners))), flat[corners].T],
                          axis=-1)
        ok = certify.interval_safety_axis_first(motion, arm.link_lengths, scene, margin,
                                             subdivisions=3)[:, 0]
        rows += [np.full(int(ok.sum()), n1 * n2 + k), [source if k < len(starts) else sink]]
        cols += [corners[ok], [n1 * n2 + k]]
        costs += [_edge_cost(np.broadcast_to(q, (int(ok.sum()), 2)), flat[corners[ok]], weights),
                  [1e-12]]
    size = n1 * n2 + len(ends) + 2
    from scipy.sparse import coo_matrix  # here: scipy costs 0.1-0.2 s of every start-up
    from scipy.sparse.csgraph import dijkstra
    graph = coo_matrix((np.concatenate(costs), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(size, size)).tocsr()
    distance, predecessors = dijkstra(graph, directed=False, indices=source,
                                      return_predecessors=True)
    steps = (float(axes[0][1] - axes[0][0]), float(axes[1][1] - axes[1][0]))
    if not np.isfinite(distance[sink]):
        return GridPath(False, np.zeros((0, 2)), math.inf, -1, -1, steps, n1 * n2, edges,
                        time.perf_counter() - started)
    nodes = [sink]
    while nodes[-1] != source:
        nodes.append(int(predecessors[nodes[-1]]))
    nodes = nodes[-2:0:-1]           # from the start node to the target node
    path = np.array([ends[n - n1 * n2] if n >= n1 * n2 else flat[n] for n in nodes])
    cost = float(np.sum(np.abs(np.diff(path, axis=0)) @ weights))
    return GridPath(True, path, cost, nodes[0] - n1 * n2, nodes[-1] - n1 * n2 - len(starts),
                    steps, n1 * n2, edges, time.perf_counter() - started)


def _edge_cost(a: FloatArray, b: FloatArray, weights: FloatArray) -> FloatArray:
    """``T`` of straight motions plus the tie-break, never 0 (see the module docstring)."""
    step = np.abs(np.asarray(b, dtype=float) - a)
    return np.maximum(step @ weights + TIE_BREAK * step.sum(axis=-1), 1e-12)


def _cell_corners(axes: list[FloatArray], index: NDArray[np.int64],
                  q: FloatArray) -> NDArray[np.int64]:
    """Nodes at the corners of the cell that holds ``q`` (rad)."""
    corners = []
    for axis, value in zip(axes, q):
        i = int(np.clip(np.searchsorted(axis, value) - 1, 0, len(axis) - 2))
        corners.append((i, i + 1))
    return np.array([index[i, j] for i in corners[0] for j in corners[1]])
