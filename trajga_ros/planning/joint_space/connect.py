"""
The fallback search: RRT-Connect in joint space, every edge certified, then shortcut.

Two trees grow from the start and the goal (Kuffner & LaValle 2000): each round draws a
configuration uniformly within the limits, extends one tree toward it by at most ``step`` and
greedily connects the other tree toward the new node (at most ``reach`` per round), then the
trees swap roles. Distances use
the weights of ``T`` (a joint that does not count still counts a little,
:data:`WEIGHT_FLOOR`), and nearest nodes are found by one vectorised distance per query. An
edge is a polyline of pieces at most :data:`PIECE` long (rad) that ``robot.certify`` proves
free with the clearance in one call; a greedy connection keeps the certified prefix of its
pieces. The path found is shortened by random shortcuts (two points of the path joined by a
certified straight line), in :func:`shortcut`; :func:`spread_knots` picks the interior knots of
a Hermite path along it.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
from numpy.typing import NDArray
from trajga_ros.planning.joint_space.problem import certify_spans
from trajga_ros.robot import Obstacles, Robot

FloatArray = NDArray[np.float64]

#: Longest straight piece (rad, L-infinity) of an edge given to the certificate (the
#: certificate halves those that need it; a greedy connection keeps whole pieces only).
PIECE = 0.25
#: Longest piece (rad) of a reported polyline: points dense enough for the controller.
REPORT_PIECE = 0.05
#: Smallest weight of a joint in the search's distance, relative to the largest.
WEIGHT_FLOOR = 0.1


class EdgeChecker:
    """Certifies straight joint-space lines as chains of short pieces (``robot.certify``)."""

    def __init__(self, robot: Robot, obstacles: Obstacles, clearance: float) -> None:
        self.robot, self.obstacles, self.clearance = robot, obstacles, clearance
        self.calls = 0

    def pieces(self, a: FloatArray, b: FloatArray, piece: float = PIECE) -> FloatArray:
        """Split the line ``a -> b`` into ``(count + 1, n)`` points, pieces <= ``piece`` (rad)."""
        count = max(1, int(np.ceil(np.max(np.abs(b - a)) / piece)))
        return a + np.linspace(0.0, 1.0, count + 1)[:, None] * (b - a)

    def prefix(self, a: FloatArray, b: FloatArray) -> tuple[FloatArray, bool]:
        """Return the certified part of ``a -> b`` from ``a`` and whether it is whole."""
        points = self.pieces(a, b)
        self.calls += 1
        ok = np.asarray(certify_spans(self.robot, points, self.obstacles, self.clearance),
                        dtype=bool)
        bad = np.flatnonzero(~ok)
        last = len(ok) if len(bad) == 0 else int(bad[0])
        return points[:last + 1], len(bad) == 0

    def free(self, a: FloatArray, b: FloatArray) -> bool:
        """Tell whether the whole line ``a -> b`` is certified."""
        return self.prefix(a, b)[1]

    def polyline_free(self, points: FloatArray) -> bool:
        """Tell whether every segment of a polyline ``(N, n)`` is certified (one call)."""
        pieces = [self.pieces(a, b)[:-1] for a, b in zip(points[:-1], points[1:])]
        self.calls += 1
        return bool(np.all(certify_spans(self.robot, np.concatenate(pieces + [points[-1:]]),
                                         self.obstacles, self.clearance)))


class _Tree:
    def __init__(self, root: FloatArray, capacity: int) -> None:
        self.nodes = np.empty((capacity, len(root)))
        self.parent = np.empty(capacity, dtype=np.int64)
        self.nodes[0], self.parent[0], self.size = root, -1, 1

    def nearest(self, q: FloatArray, metric: FloatArray) -> int:
        d = (self.nodes[:self.size] - q) * metric
        return int(np.argmin(np.einsum('ij,ij->i', d, d)))

    def add(self, q: FloatArray, parent: int) -> int:
        self.nodes[self.size], self.parent[self.size] = q, parent
        self.size += 1
        return self.size - 1

    def branch(self, index: int) -> FloatArray:
        path = []
        while index >= 0:
            path.append(self.nodes[index])
            index = int(self.parent[index])
        return np.array(path)


def rrt_connect(checker: EdgeChecker, start: FloatArray, goal: FloatArray, limits: FloatArray,
                weights: FloatArray, rng: np.random.Generator, deadline: float,
                should_stop: Callable[[], bool] | None = None, step: float = 0.5,
                reach: float = 2.0, max_nodes: int = 20000,
                clock: Callable[[], float] = time.perf_counter) -> tuple[FloatArray | None, str]:
    """
    Find a certified polyline from ``start`` to ``goal`` (module docstring), or None.

    :param limits: ``(n, 2)`` finite sampling box (rad or m).
    :param weights: ``(n,)`` weights of ``T``.
    :param step: longest extension (rad, in the weighted distance).
    :param reach: longest greedy connection of the other tree per round (rad, likewise).
    :param clock: the clock ``deadline`` is read on (s).
    :return: the waypoints ``(N, n)`` and ``''``, or None and why it stopped (``'time'``,
        ``'cancelled'``, ``'nodes'``).
    """
    metric = np.maximum(weights, WEIGHT_FLOOR * np.max(weights))
    trees = [_Tree(start, max_nodes + 64), _Tree(goal, max_nodes + 64)]
    start_tree = trees[0]
    if clock() > deadline:
        return None, 'time'
    if checker.free(start, goal):
        return np.array([start, goal]), ''
    while trees[0].size + trees[1].size < max_nodes:
        if clock() > deadline:
            return None, 'time'
        if should_stop is not None and should_stop():
            return None, 'cancelled'
        grow, other = trees
        target = limits[:, 0] + rng.random(len(start)) * (limits[:, 1] - limits[:, 0])
        near = grow.nearest(target, metric)
        delta = target - grow.nodes[near]
        length = np.linalg.norm(delta * metric)
        new = grow.nodes[near] + delta * min(1.0, step / max(length, 1e-12))
        points, whole = checker.prefix(grow.nodes[near], new)
        if len(points) < 2:
            trees.reverse()
            continue
        index = grow.add(points[-1], near)
        # Greedy connection of the other tree toward the new node.
        near_other = other.nearest(points[-1], metric)
        # At most ``reach`` toward it per round: a long blocked line costs a long certificate.
        start_other = other.nodes[near_other]
        gap = np.linalg.norm((points[-1] - start_other) * metric)
        aim = points[-1] if gap <= reach else start_other + (points[-1] - start_other) * (
            reach / gap)
        chain, reached = checker.prefix(start_other, aim)
        reached = reached and gap <= reach
        if reached:
            # Root of grow .. new node, then near_other .. root of other: start to goal
            # when grow is the start's tree, goal to start otherwise.
            path = np.concatenate([grow.branch(index)[::-1], other.branch(near_other)])
            return (path if grow is start_tree else path[::-1]), ''
        if len(chain) > 1:
            other.add(chain[-1], near_other)
        trees.reverse()
    return None, 'nodes'


def shortcut(checker: EdgeChecker, path: FloatArray, rng: np.random.Generator,
             deadline: float, attempts: int = 100,
             clock: Callable[[], float] = time.perf_counter,
             cost: Callable[[FloatArray], float] | None = None,
             good_enough: float = 0.0) -> FloatArray:
    """
    Shorten a certified polyline by random shortcuts, each a certified straight line.

    No shortcut is tried after ``deadline`` on ``clock`` (s), nor once ``cost(path)`` (rad,
    e.g. ``T``) is at most ``good_enough``.

    :return: the shortened waypoints (the ends kept); every segment certified.
    """
    path = np.asarray(path, dtype=float)
    # Greedy pass: from each kept point, the farthest waypoint it sees directly.
    kept, i = [path[0]], 0
    while i < len(path) - 1 and clock() < deadline:
        j = len(path) - 1
        while j > i + 1 and (clock() > deadline
                             or not checker.free(path[i], path[j])):
            j = i + 1 if clock() > deadline else \
                (i + 1 + j) // 2 if j - i > 4 else j - 1
        kept.append(path[j])
        i = j
    if i < len(path) - 1:
        kept.extend(path[i + 1:])
    path = np.array(kept)
    for _ in range(attempts):
        if len(path) < 3 or clock() > deadline or (cost is not None
                                                    and cost(path) <= good_enough):
            break
        # Two points on the polyline (anywhere along two segments) joined directly.
        a, b = np.sort(rng.choice(len(path) - 1, size=2, replace=len(path) == 2))
        if b <= a:
            continue
        sa, sb = rng.random(2)
        pa = path[a] + sa * (path[a + 1] - path[a])
        pb = path[b] + sb * (path[b + 1] - path[b])
        if checker.free(pa, pb):
            path = np.concatenate([path[:a + 1], [pa, pb], path[b + 1:]])
    return path


def partial_shortcut(checker: EdgeChecker, path: FloatArray, rng: np.random.Generator,
                     deadline: float, cost: Callable[[FloatArray], float], good_enough: float,
                     attempts: int = 60, points: int = 33,
                     clock: Callable[[], float] = time.perf_counter) -> FloatArray:
    """
    Lower a certified polyline's ``cost`` by shortcuts of one joint at a time.

    The partial shortcut of Geraerts & Overmars (2007): the path's segments are split into
    about ``points`` points in all (the same polyline); an attempt picks two of them and one
    joint, and moves that joint linearly between them while the others keep their motion.
    ``T`` sums each joint's own travel, so this removes a joint's detours where a full shortcut
    would be blocked. The joint is drawn by its wasted travel (beyond its net motion), the span
    at random or, one time in three, the whole path. An
    attempt is kept when the changed part is certified and ``cost`` drops. None starts after
    ``deadline`` on ``clock`` (s) or once ``cost`` is at most ``good_enough``.

    :return: the new waypoints (ends kept); every segment certified.
    """
    path = np.asarray(path, dtype=float)
    lengths = np.linalg.norm(np.diff(path, axis=0), axis=1)
    if len(path) < 3 or lengths.sum() <= 0.0:
        return path
    # The same polyline (its waypoints kept), each segment split in proportion to its length.
    split = np.maximum(1, np.rint(points * lengths / lengths.sum())).astype(int)
    dense = np.concatenate([a + (b - a) * (np.arange(k) / k)[:, None]
                            for a, b, k in zip(path[:-1], path[1:], split)] + [path[-1:]])
    points = len(dense)
    best = cost(dense)
    for _ in range(attempts):
        if clock() > deadline or best <= good_enough:
            break
        # The joint by its wasted travel (travel beyond its net motion), the span at random or,
        # one time in three, the whole path.
        steps = np.abs(np.diff(dense, axis=0))
        excess = np.maximum(steps.sum(axis=0) - np.abs(dense[-1] - dense[0]), 0.0)
        if excess.sum() <= 1e-12:
            break
        joint = int(rng.choice(len(excess), p=excess / excess.sum()))
        a, b = (0, points - 1) if rng.random() < 1 / 3 else \
            np.sort(rng.choice(points, size=2, replace=False))
        if b - a < 2:
            continue
        trial = dense.copy()
        trial[a:b + 1, joint] = np.linspace(dense[a, joint], dense[b, joint], b - a + 1)
        value = cost(trial)
        if value < best - 1e-12 and checker.polyline_free(trial[a:b + 1]):
            dense, best = trial, value
    return dense


def spread_knots(polyline: FloatArray, most: int) -> FloatArray:
    """
    Interior knots along a polyline: its waypoints, long segments split evenly (``<= most``).

    The Hermite cubic spends one unit of parameter per knot interval, so knots about evenly
    spaced along the polyline keep it from overshooting; with more than ``most`` interior
    waypoints, ``most`` points evenly spaced along the polyline instead.
    """
    lengths = np.linalg.norm(np.diff(polyline, axis=0), axis=1)
    if len(polyline) - 2 > most:
        length = np.concatenate([[0.0], np.cumsum(lengths)])
        at = np.linspace(0.0, length[-1], most + 2)[1:-1]
        return np.stack([np.interp(at, length, polyline[:, j])
                         for j in range(polyline.shape[1])], 1)
    pieces = np.ones(len(lengths), dtype=int)
    for _ in range(most + 1 - len(lengths)):
        pieces[np.argmax(lengths / pieces)] += 1
    points = [a + (b - a) * s for a, b, count in zip(polyline[:-1], polyline[1:], pieces)
              for s in np.arange(count) / count]
    return np.array(points[1:])
