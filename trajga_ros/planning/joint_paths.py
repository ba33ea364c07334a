"""
Joint paths that are not Hermite curves: the straight joint motion and certified polylines.

The reported path is always a joint polyline executed piecewise linearly, certified interval by
interval with the execution margin (:attr:`PlanningProblem.execution_margin`). Besides the GA's
Hermite paths, two others can be reported:

- **The straight joint motion** from the start to the target. Each joint moves monotonically,
  so its ``T`` is ``mu |dq1| + (1 - mu) |dq2|``, the least ``T`` of any path between these two
  configurations (a lower bound, by the triangle inequality): when it is collision-free, it is
  the optimum. Near the edge of the reach, where end-effector curves are ill-conditioned, it is
  also what the smooth path model approaches with difficulty.
- **A certified grid path** (:mod:`trajga_ros.planning.cspace`), shortened where a straight
  motion between two of its vertices is certified (never longer in ``T``: a straight motion is
  the least ``T`` between its ends), then densified.

Both are densified so that no joint moves more than :data:`DENSE_STEP` between two points: the
time parameterisation's spline through the points then stays close to the checked polyline.

**Two joints.** This module is part of the paper's task-space planner for the planar two-link
arm (:mod:`trajga_ros.robot.two_link`): it assumes two joints and that arm's geometry.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.core.objective import joint_motion_cost_axis_first, joint_weights
from trajga_ros.planning.problem import PlanningProblem
from trajga_ros.robot.two_link import certify

FloatArray = NDArray[np.float64]

#: Largest joint motion (rad) between two points of a reported straight or grid path.
DENSE_STEP = math.radians(0.5)
#: Where a detour (:func:`detours`) turns joint 1 at its level, as fractions ``(a, b)`` of
#: joint 1's way from the start to the target.
DETOUR_TURNS = ((0.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 0.5), (0.2, 0.8), (-0.2, -0.2),
                (1.2, 1.2))
#: Halvings the check may make of an interval
#: (:func:`trajga_ros.robot.two_link.collision.interval_safety_axis_first`).
SUBDIVISIONS = 6


def densify(q_path: ArrayLike, max_step: float = DENSE_STEP) -> FloatArray:
    """
    Insert points on a joint polyline so that no joint moves more than ``max_step`` between two.

    :param q_path: joint angles (rad), shape ``(n, dof)``.
    :return: the same polyline with extra points, shape ``(m, dof)``, ``m >= n``.
    """
    q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
    pieces = [q_path[:1]]
    for a, b in zip(q_path[:-1], q_path[1:]):
        count = max(1, math.ceil(float(np.max(np.abs(b - a))) / max_step - 1e-9))
        pieces.append(a + np.linspace(0.0, 1.0, count + 1)[1:, None] * (b - a))
    return np.concatenate(pieces)


def certified(problem: PlanningProblem, q_path: ArrayLike) -> bool:
    """
    Tell whether a joint polyline stays inside the limits and passes the continuous check.

    :param q_path: joint angles (rad), shape ``(n, dof)``, executed piecewise linearly.
    """
    q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
    if not np.all(problem.arm.within_limits(q_path)):
        return False
    if len(q_path) < 2:
        return True
    safe = certify.interval_safety_axis_first(q_path.T, problem.arm.link_lengths, problem.scene,
                                           problem.execution_margin, SUBDIVISIONS)
    return bool(np.all(safe))


def cost(problem: PlanningProblem, q_path: ArrayLike) -> float:
    """``T`` (rad) of a joint path (eq. 6, 7)."""
    q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
    return float(joint_motion_cost_axis_first(q_path.T, joint_weights(problem.mu)))


def straight_motion(problem: PlanningProblem, q_start: FloatArray,
                    q_target: FloatArray) -> FloatArray | None:
    """
    Return the straight joint motion, densified, when it is collision-free; None otherwise.

    :param q_start: joint angles (rad) at the start.
    :param q_target: joint angles (rad) at the target.
    """
    path = densify(np.stack([q_start, q_target]))
    return path if certified(problem, path) else None


def detours(problem: PlanningProblem, q_start: FloatArray, q_target: FloatArray,
            levels: int = 6) -> list[FloatArray]:
    """
    Joint polylines that go round what blocks the straight joint motion: seeds for the GA.

    An optimal path that is not the straight joint motion folds or stretches the elbow out of
    the way: joint 2 leaves its range between the ends for a level ``h``, while joint 1 turns
    (``T`` grows by ``2 (1 - mu)`` times the excursion). Each detour moves joint 2 to ``h``,
    joint 1 along (part of) its way at ``h``, and joint 2 back: corners at joint 1 angles
    ``q1s + a (q1t - q1s)`` and ``q1s + b (q1t - q1s)`` for ``(a, b)`` in :data:`DETOUR_TURNS`
    (clipped to the limits), and ``levels`` levels of ``h`` on each side, equally spaced from
    the ends' range to the limit.

    :param q_start: joint angles (rad) at the start.
    :param q_target: joint angles (rad) at the target.
    :return: polylines (rad), each of shape ``(4, 2)``, start to target.
    """
    (low1, high1), (low2, high2) = problem.arm.joint_limits
    inside = 1e-3 * (high2 - low2)
    top, bottom = max(q_start[1], q_target[1]), min(q_start[1], q_target[1])
    heights = np.concatenate([np.linspace(top, high2 - inside, levels + 1)[1:],
                              np.linspace(bottom, low2 + inside, levels + 1)[1:]])
    corners = np.clip(q_start[0] + np.array(DETOUR_TURNS) * (q_target[0] - q_start[0]),
                      low1, high1)                                        # (turns, 2)
    count = len(heights) * len(corners)
    paths = np.empty((count, 4, 2))
    paths[:, 0], paths[:, 3] = q_start, q_target
    paths[:, 1:3, 0] = np.tile(corners, (len(heights), 1))
    paths[:, 1:3, 1] = np.repeat(heights, len(corners))[:, None]
    return list(paths)


def points_along(problem: PlanningProblem, paths: ArrayLike) -> FloatArray:
    """
    Interior points on many joint polylines at once, as :meth:`PathModel.values_along` puts them.

    The ``k`` points are the end-effector positions at ``i / (k + 1)`` of each polyline's
    length in ``T`` (plus ``1e-9`` times the plain joint motion), ``i = 1 .. k``.

    :param paths: joint polylines (rad) with the same number of vertices, shape ``(p, n, 2)``.
    :return: the candidates, shape ``(p, 2k)``.
    """
    paths = np.asarray(paths, dtype=float)
    k = problem.interior_points
    step = np.abs(np.diff(paths, axis=1))
    lengths = step @ joint_weights(problem.mu) + 1e-9 * step.sum(axis=-1)     # (p, n - 1)
    cumulative = np.concatenate([np.zeros((len(paths), 1)), np.cumsum(lengths, axis=1)], axis=1)
    where = cumulative[:, -1:] * np.arange(1, k + 1) / (k + 1)                # (p, k)
    segment = np.clip(np.sum(cumulative[:, None, 1:-1] <= where[:, :, None], axis=-1), 0,
                      paths.shape[1] - 2)
    rows = np.arange(len(paths))[:, None]
    span = lengths[rows, segment]
    fraction = np.where(span > 0, (where - cumulative[rows, segment]) / np.where(span > 0, span,
                                                                                 1.0), 0.0)
    q = paths[rows, segment] + fraction[..., None] * (paths[rows, segment + 1]
                                                      - paths[rows, segment])
    return problem.arm.forward(q.reshape(-1, 2)).reshape(len(paths), 2 * k)


def shorten(problem: PlanningProblem, q_path: ArrayLike) -> FloatArray:
    """
    Replace runs of a certified joint polyline by straight motions where those are certified.

    From each kept vertex the farthest later vertex joined to it by a certified straight motion
    is kept next (greedy): ``T`` never grows, corners (where the arm must slow down) drop.

    :param q_path: a certified polyline (rad), shape ``(n, dof)``.
    :return: its kept vertices, shape ``(m, dof)``, ``m <= n``.
    """
    q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
    kept = [0]
    while kept[-1] < len(q_path) - 1:
        i = kept[-1]
        later = q_path[i + 1:]
        motions = np.stack([np.broadcast_to(q_path[i], later.shape), later], axis=-1)
        safe = certify.interval_safety_axis_first(np.moveaxis(motions, 1, 0),
                                               problem.arm.link_lengths, problem.scene,
                                               problem.execution_margin, SUBDIVISIONS)[:, 0]
        reach = np.flatnonzero(safe)
        kept.append(i + 1 + int(reach[-1]) if len(reach) else i + 1)
    return q_path[kept]


def report_polyline(problem: PlanningProblem, q_path: ArrayLike) -> FloatArray | None:
    """
    Shorten and densify a certified grid path, and check the result again.

    :return: the path to report (rad), shape ``(n, dof)``; the densified original when the
        shortened one does not pass; None when neither does.
    """
    q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
    for candidate in (shorten(problem, q_path), q_path):
        dense = densify(candidate)
        if certified(problem, dense):
            return dense
    return None
