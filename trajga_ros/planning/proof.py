"""
Proof that no collision-free path exists: an optimistic model of the free joint space.

A certified path proves a scene solvable; finding none on a grid proves nothing (the way may be
narrower than a cell). This module decides the other way: it builds a graph that holds **every**
collision-free joint path, so that a graph with no start joined to a target is a proof.

**Cells.** The box of the joint limits is cut into closed cells (the cells of
:mod:`trajga_ros.planning.cspace`, half-widths ``a1``, ``a2``). Over a cell, with ``q_c`` its
centre, no point of link 1 moves more than ``d1 = L1 a1`` from where it is at ``q_c``, and no
point of link 2 more than ``d2 = L1 a1 + L2 (a1 + a2)``; the coordinates ``(s, f)`` of an
obstacle ``p`` in link ``j``'s frame (:mod:`trajga_ros.robot.two_link.collision`) change by at most
``e1 = |p| a1`` and ``e2 = L1 a1 + (a1 + a2)(|p| + L1)``. A configuration is free when every link
is farther than the clearance ``c`` from every obstacle.

- A cell is **blocked** when some link is within ``c`` of some obstacle all over it: its centre
  is within ``c - d_j`` of the obstacle, or (below) neither side of the link is open.
- **Sides.** Where ``0 < s < L_j`` all over the cell (``s(q_c) -+ e_j`` inside), the distance
  is ``|f|``, so a free configuration has ``f > c`` or ``f < -c``, and a path that stays there
  cannot change the sign of ``f`` without touching ``p``. The ``+`` side is open in the cell
  when ``f(q_c) + e_j > c``, the ``-`` side when ``f(q_c) - e_j < -c``; a cell where both are
  open, on some link and obstacle (a *tracked* pair), holds one **node per choice of sides**,
  other cells one node. This is what lets a clearance-0 obstacle, a curve in joint space that
  blocks no cell, still cut the space in two.
- **Edges** join the nodes of two cells that share a side or a corner (8 neighbours) and agree
  on the side of every pair both track. A pair is tracked wherever ``0 < s < L_j`` over the
  cell and ``|f(q_c)| <= c + 3 e_j``: every neighbour of a cell with both sides open is then
  tracked too (centres one cell apart differ by at most ``2 e_j`` in ``f``), unless ``s``
  leaves the link there, where a path may indeed pass round the link's end. Tracking fewer
  pairs (the model keeps at most :data:`MAX_CHOICES` choices per cell) only adds edges.

**The argument.** Take a collision-free path ``q(t)``, ``t`` in ``[0, 1]``. At each ``t``,
every closed cell holding ``q(t)`` is not blocked, and the node of that cell matching the sides
of ``q(t)`` is *visited*. The nodes visited at one instant share the point ``q(t)``: their cells
touch and their sides agree, so they are joined. The instants a node is visited form a closed
set (inside a cell the sides of the tracked pairs cannot change along a free path: ``f != 0``
there). ``[0, 1]`` is the union of these finitely many closed sets; if the visited nodes split
into two groups with no edge between them, no instant belongs to both, and ``[0, 1]`` would be
the union of two disjoint non-empty closed sets, which a connected interval is not. So the
visited nodes are connected, and a node of the start is joined to a node of the target.
Contrapositive: when no start node is joined to a target node, **no collision-free path
exists** at this clearance (the planner's margins are not used: the proof is about the scene).
The box is the whole joint space (joint angles do not wrap at their limits); every start and
target configuration the planner may use (:meth:`TwoLinkArm.representatives`) is a source or a
sink. Finer cells prove more scenes, never fewer true ones.

**Two joints.** This module is part of the paper's task-space planner for the planar two-link
arm (:mod:`trajga_ros.robot.two_link`): it assumes two joints and that arm's geometry.
"""

from __future__ import annotations

from dataclasses import dataclass
import time
from typing import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.planning import cspace
from trajga_ros.planning.cspace import grid_axes
from trajga_ros.robot.two_link.collision import link_coordinates, Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Most tracked pairs with both sides open in one cell (2 ** this many nodes); the others are
#: not tracked there, which keeps the model optimistic (and the proof valid).
MAX_CHOICES = 3
#: The 8-neighbourhood as 4 undirected offsets (joint 1, joint 2).
_OFFSETS = ((1, 0), (0, 1), (1, 1), (1, -1))


@dataclass(frozen=True)
class Proof:
    """
    The verdict of the optimistic model.

    :ivar proven: True when no collision-free path joins a start to a target.
    :ivar cells: cells of the grid.
    :ivar blocked: cells in collision all over.
    :ivar nodes: nodes of the model (cells times side choices).
    :ivar steps: the cell sizes (rad) of joints 1 and 2.
    :ivar elapsed_s: wall time (s).
    """

    proven: bool
    cells: int
    blocked: int
    nodes: int
    steps: tuple[float, float]
    elapsed_s: float


def prove_no_path(arm: TwoLinkArm, scene: Scene, starts: ArrayLike, targets: ArrayLike,
                  resolution: float, *, should_stop: Callable[[], bool] | None = None
                  ) -> Proof | None:
    """
    Decide whether the optimistic model joins any start to any target (the module docstring).

    :param arm: the arm; the cells cover its joint limits.
    :param scene: the obstacles (m) and clearance (m).
    :param starts: start configurations (rad), shape ``(s, 2)``, collision-free.
    :param targets: target configurations (rad), shape ``(t, 2)``, collision-free.
    :param resolution: the largest cell size (rad).
    :param should_stop: polled between blocks of obstacles; True abandons the proof.
    :return: the verdict (``proven`` True only when it is a proof), or None when stopped.
    """
    started = time.perf_counter()
    axes = grid_axes(arm.joint_limits, resolution)
    centres = [0.5 * (axis[1:] + axis[:-1]) for axis in axes]
    shape = (len(centres[0]), len(centres[1]))
    half = np.array([axes[0][1] - axes[0][0], axes[1][1] - axes[1][0]]) / 2.0
    steps = (float(2 * half[0]), float(2 * half[1]))
    obstacles = scene.relevant_to(arm.outer_radius).obstacles
    tables = _cell_tables(arm, obstacles, scene.clearance, centres, half, should_stop)
    if tables is None:
        return None
    blocked, cell, pair, code = tables
    cell, pair, code, bit, choices = _choices(cell, pair, code, blocked.size)
    counts = np.where(blocked.ravel(), 0, 1 << choices)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    nodes = int(offsets[-1])
    rows, cols = _edges(shape, blocked, counts, offsets, cell, pair, code, bit)
    from scipy.sparse import coo_matrix  # here: scipy costs 0.1-0.2 s of every start-up
    from scipy.sparse.csgraph import connected_components
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(nodes, nodes))
    _, component = connected_components(graph, directed=False)
    ends = []
    for points in (starts, targets):
        found = _end_nodes(arm, obstacles, axes, shape, offsets, counts, cell, pair, code, bit,
                           np.atleast_2d(np.asarray(points, dtype=float)))
        if found is None:            # an end in a blocked cell: the model cannot be trusted
            return Proof(False, blocked.size, int(blocked.sum()), nodes, steps,
                         time.perf_counter() - started)
        ends.append(set(component[found].tolist()))
    proven = not (ends[0] & ends[1])
    return Proof(proven, blocked.size, int(blocked.sum()), nodes, steps,
                 time.perf_counter() - started)


def _bounds(arm: TwoLinkArm, radii: FloatArray, half: FloatArray) -> tuple[FloatArray, ...]:
    """Per link (rows) and obstacle: how far ``s``, ``f`` and the link can move in a cell."""
    l1, l2 = arm.link_lengths
    a1, a2 = half
    coordinates = np.stack([radii * a1, l1 * a1 + (a1 + a2) * (radii + l1)])
    links = np.array([l1 * a1, l1 * a1 + l2 * (a1 + a2)])[:, None]
    return coordinates, np.broadcast_to(links, coordinates.shape)


def _cell_tables(arm: TwoLinkArm, obstacles: FloatArray, clearance: float,
                 centres: list[FloatArray], half: FloatArray,
                 should_stop: Callable[[], bool] | None
                 ) -> tuple[NDArray[np.bool_], IntArray, IntArray, NDArray[np.int8]] | None:
    """
    Classify every cell against every (link, obstacle) pair that can matter to it.

    Only a pair whose link comes within ``c + 3 e_j`` of the obstacle somewhere in a cell can
    block it or be tracked there; cells are taken in blocks of :data:`cspace.BLOCK` squared,
    and each block only against the obstacles that can come that near
    (:func:`cspace.near_obstacles`).

    :return: ``(blocked (n1, n2), cell, pair, code)``: the tracked entries, ``pair = link *
        obstacles + obstacle``, ``code`` +1 or -1 (one side open) or 0 (both open).
    """
    n1, n2 = len(centres[0]), len(centres[1])
    blocked = np.zeros(n1 * n2, dtype=bool)
    found: list[tuple[IntArray, IntArray, NDArray[np.int8]]] = []
    c, size = clearance, cspace.BLOCK
    lows = np.array([(i, j) for i in range(0, n1, size) for j in range(0, n2, size)])
    highs = np.minimum(lows + size - 1, [n1 - 1, n2 - 1])
    low_q = np.stack([centres[0][lows[:, 0]], centres[1][lows[:, 1]]], axis=1) - half
    high_q = np.stack([centres[0][highs[:, 0]], centres[1][highs[:, 1]]], axis=1) + half
    widest, _ = _bounds(arm, np.array([arm.outer_radius + c]), half)
    near = cspace.near_obstacles(arm, obstacles, 0.5 * (low_q + high_q),
                                 0.5 * (high_q - low_q), c + 3.0 * float(widest.max()))
    lengths = arm.link_lengths[:, None]
    for count, ((i, j), close) in enumerate(zip(lows, near)):
        if not close.any():
            continue
        if should_stop is not None and count % 64 == 0 and should_stop():
            return None
        which = np.flatnonzero(close)
        rows, cols = np.meshgrid(np.arange(i, min(i + size, n1)),
                                 np.arange(j, min(j + size, n2)), indexing='ij')
        index = (rows * n2 + cols).ravel()
        q = np.stack([centres[0][rows.ravel()], centres[1][cols.ravel()]], axis=1)
        s, f = link_coordinates(q, arm.link_lengths, obstacles[which])   # (cells, 2, o)
        motion, moves = _bounds(arm, np.hypot(*obstacles[which].T), half)  # (2, o)
        inside = (s - motion > 0.0) & (s + motion < lengths)
        plus, minus = f + motion > c, f - motion < -c
        outside = np.maximum(np.maximum(-s, s - lengths), 0.0)
        touch = np.hypot(outside, f) + moves <= c
        blocked[index] |= np.any((inside & ~plus & ~minus) | (~inside & touch), axis=(1, 2))
        tracked = inside & (np.abs(f) <= c + 3.0 * motion) & (plus | minus)
        cells, links, obstacle = np.nonzero(tracked)
        codes = np.where(plus[tracked] & minus[tracked], 0,
                         np.where(plus[tracked], 1, -1)).astype(np.int8)
        found.append((index[cells], links * len(obstacles) + which[obstacle], codes))
    if not found:
        return blocked.reshape(n1, n2), np.zeros(0, np.int64), np.zeros(0, np.int64), \
            np.zeros(0, np.int8)
    cell, pair, code = (np.concatenate(parts) for parts in zip(*found))
    return blocked.reshape(n1, n2), cell, pair, code


def _choices(cell: IntArray, pair: IntArray, code: NDArray[np.int8], cells: int
             ) -> tuple[IntArray, IntArray, NDArray[np.int8], IntArray, IntArray]:
    """
    Give each open-both-ways entry of a cell its bit in the cell's node index.

    Entries beyond :data:`MAX_CHOICES` in a cell are dropped (not tracked there).

    :return: the kept entries sorted by ``(pair, cell)``, their bits (-1 for one-sided ones)
        and the number of choices per cell.
    """
    order = np.lexsort((pair, cell))
    cell, pair, code = cell[order], pair[order], code[order]
    bit = np.full(len(cell), -1, dtype=np.int64)
    both = np.flatnonzero(code == 0)
    if len(both):
        first = np.r_[0, np.flatnonzero(np.diff(cell[both])) + 1]
        rank = np.arange(len(both)) - np.repeat(first, np.diff(np.r_[first, len(both)]))
        bit[both] = rank
    keep = bit < MAX_CHOICES
    cell, pair, code, bit = cell[keep], pair[keep], code[keep], bit[keep]
    choices = np.bincount(cell[bit >= 0], minlength=cells).astype(np.int64)
    order = np.lexsort((cell, pair))
    return cell[order], pair[order], code[order], bit[order], choices


def _edges(shape: tuple[int, int], blocked: NDArray[np.bool_], counts: IntArray,
           offsets: IntArray, cell: IntArray, pair: IntArray, code: NDArray[np.int8],
           bit: IntArray) -> tuple[IntArray, IntArray]:
    """Join the nodes of touching cells that agree on every pair both track."""
    n1, n2 = shape
    index = np.arange(n1 * n2).reshape(shape)
    open_cells = ~blocked
    keys = pair * (n1 * n2) + cell
    rows, cols = [], []
    for d1, d2 in _OFFSETS:
        a = index[max(0, -d1):n1 - max(0, d1), max(0, -d2):n2 - max(0, d2)]
        b = index[max(0, d1):n1 + min(0, d1), max(0, d2):n2 + min(0, d2)]
        ok = open_cells.ravel()[a.ravel()] & open_cells.ravel()[b.ravel()]
        a, b = a.ravel()[ok], b.ravel()[ok]
        edge_of = np.full(n1 * n2, -1, dtype=np.int64)
        edge_of[a] = np.arange(len(a))
        sizes = counts[a] * counts[b]
        base = np.concatenate([[0], np.cumsum(sizes)])
        excluded = np.zeros(int(base[-1]), dtype=bool)
        # Entries of a cell whose neighbour in this direction tracks the same pair.
        shift = d1 * n2 + d2
        i1, i2 = np.divmod(cell, n2)
        inside = (i1 + d1 >= 0) & (i1 + d1 < n1) & (i2 + d2 >= 0) & (i2 + d2 < n2)
        mine = np.flatnonzero(inside & (edge_of[np.where(inside, cell, 0)] >= 0))
        target = keys[mine] + shift
        where = np.minimum(np.searchsorted(keys, target), len(keys) - 1)
        match = keys[where] == target
        mine, theirs = mine[match], where[match]
        # Two one-sided entries agree (nothing to exclude) or disagree (the whole edge goes).
        fixed = (code[mine] != 0) & (code[theirs] != 0)
        dead = np.zeros(len(a), dtype=bool)
        dead[edge_of[cell[mine[fixed & (code[mine] != code[theirs])]]]] = True
        mine, theirs = mine[~fixed], theirs[~fixed]
        if len(mine):
            e = edge_of[cell[mine]]
            per = sizes[e]
            k = np.repeat(np.arange(len(mine)), per)
            combo = np.arange(int(per.sum())) - np.repeat(np.cumsum(per) - per, per)
            width = counts[cell[theirs]][k]
            mask_a, mask_b = combo // width, combo % width
            side_a = _side(code[mine][k], bit[mine][k], mask_a)
            side_b = _side(code[theirs][k], bit[theirs][k], mask_b)
            # Set, never or-ed in place: a combo index repeats across pairs.
            excluded[(base[e][k] + combo)[side_a != side_b]] = True
        k = np.repeat(np.arange(len(a)), sizes)
        combo = np.arange(int(base[-1])) - base[k]
        width = counts[b][k]
        keep = ~excluded & ~dead[k]
        rows.append(offsets[a[k]][keep] + (combo // width)[keep])
        cols.append(offsets[b[k]][keep] + (combo % width)[keep])
    return np.concatenate(rows), np.concatenate(cols)


def _side(code: NDArray[np.int8], bit: IntArray, mask: IntArray) -> IntArray:
    """Read the side (+1, -1) of entries: their code, or the node's choice where both are open."""
    chosen = np.where(((mask >> np.maximum(bit, 0)) & 1) == 1, 1, -1)
    return np.where(code == 0, chosen, code)


def _end_nodes(arm: TwoLinkArm, obstacles: FloatArray, axes: list[FloatArray],
               shape: tuple[int, int], offsets: IntArray, counts: IntArray, cell: IntArray,
               pair: IntArray, code: NDArray[np.int8], bit: IntArray,
               points: FloatArray) -> IntArray | None:
    """Nodes visited at the ends: every closed cell holding a point, the point's sides."""
    found = []
    for q in points:
        ranges = []
        for axis, value in zip(axes, q):
            low = int(np.clip(np.searchsorted(axis, value, side='right') - 1, 0, len(axis) - 2))
            ranges.append([i for i in (low - 1, low, low + 1) if 0 <= i < len(axis) - 1
                           and axis[i] - 1e-12 <= value <= axis[i + 1] + 1e-12])
        for i in ranges[0]:
            for j in ranges[1]:
                c = i * shape[1] + j
                if counts[c] == 0:
                    return None
                mask = 0
                for entry in np.flatnonzero((cell == c) & (bit >= 0)):
                    link, which = divmod(int(pair[entry]), len(obstacles))
                    _, f = link_coordinates(q, arm.link_lengths, obstacles[which:which + 1])
                    mask |= int(f[link, 0] > 0.0) << int(bit[entry])
                found.append(int(offsets[c]) + mask)
    return np.array(found, dtype=np.int64)
