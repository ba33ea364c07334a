"""
The path model the GA searches for a chain: a Hermite cubic in joint space.

A candidate is ``k`` interior joint points ``(k * n,)`` (the genes). With the start and the goal
they are the knots of the parametric Hermite cubic of :mod:`trajga_ros.core.hermite` (the
paper's eq. 2, 8, 9 per joint, with the finite-difference tangent rule), sampled at ``m + 1``
evenly spaced parameters: one matrix product for a whole population
(:func:`~trajga_ros.core.hermite.sampling_matrix` is dimension-free). The path's cost is the
weighted joint rotation of its samples, ``T = sum_i w_i sum_j |dq_ij|`` (eq. 6, 7 for ``n``
joints); it is feasible when every sample is within the joint limits and the robot certifies
every straight segment between consecutive samples (``robot.certify``) with the clearance and
the execution margin. Infeasible candidates get a violation: ``1 +`` the limit excess (rad)
when a sample leaves the limits (not certified, that is not needed to rank them), else the
fraction of segments not certified from the ends: a chain's certificate goes from the start
forward and from the goal backward, each up to its first refused segment (those between count
as not certified; :func:`~trajga_ros.planning.joint_space.problem.certify_spans`), so a
refuted path costs about what its certified ends cost. (A first filter by ``robot.clearance``
at the samples was tried and dropped: on the Panda it costs more than the certificate itself.)

With the interior points evenly spaced on the straight line the cubic is that line (the rule
reproduces linear functions): the least ``T`` of all paths is in the model.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.hermite import sampling_matrix
from trajga_ros.planning.joint_space.problem import certify_spans, JointSpaceProblem

FloatArray = NDArray[np.float64]

#: Joints without finite limits are searched within this distance (rad) of the ends.
UNBOUNDED_REACH = np.pi


class HermiteJointModel:
    """
    Paths through ``start``, ``k`` interior points and ``goal``, scored for the GA.

    :param problem: the request (robot, obstacles, weights, steps).
    :param start: ``(n,)`` start configuration.
    :param goal: ``(n,)`` goal configuration.
    :param check_clearance: the distance (m) certified: the clearance plus the margin.
    :param interior_points: ``k`` (default the problem's).
    """

    def __init__(self, problem: JointSpaceProblem, start: FloatArray, goal: FloatArray,
                 check_clearance: float, interior_points: int | None = None) -> None:
        self.problem = problem
        self.robot = problem.robot
        self.start = np.asarray(start, dtype=float)
        self.goal = np.asarray(goal, dtype=float)
        self.check_clearance = float(check_clearance)
        self.k = problem.interior_points if interior_points is None else int(interior_points)
        self.n = problem.dof
        limits = np.asarray(self.robot.joint_limits, dtype=float)
        low = np.minimum(self.start, self.goal) - UNBOUNDED_REACH
        high = np.maximum(self.start, self.goal) + UNBOUNDED_REACH
        self.limits = np.stack([np.where(np.isfinite(limits[:, 0]), limits[:, 0], low),
                                np.where(np.isfinite(limits[:, 1]), limits[:, 1], high)], 1)
        self.lower = np.tile(self.limits[:, 0], self.k)
        self.upper = np.tile(self.limits[:, 1], self.k)
        self.evaluations = 0
        self._memo: dict[bytes, tuple[float, float]] = {}

    @property
    def straight(self) -> FloatArray:
        """Genes of the straight joint-space line: interior points evenly spaced on it."""
        s = np.arange(1, self.k + 1) / (self.k + 1)
        return (self.start + s[:, None] * (self.goal - self.start)).reshape(-1)

    @property
    def lower_bound(self) -> float:
        """``T`` of the straight line (rad): no path between the ends has less."""
        return float(np.abs(self.goal - self.start) @ self.problem.weights)

    def knots(self, values: FloatArray) -> FloatArray:
        """Knots ``(p, k + 2, n)`` of genes ``(p, k * n)``."""
        values = np.asarray(values, dtype=float).reshape(-1, self.k, self.n)
        ends = np.broadcast_to(self.start, (len(values), 1, self.n))
        return np.concatenate([ends, values, np.broadcast_to(self.goal, ends.shape)], axis=1)

    def sample(self, values: FloatArray, steps: int | None = None) -> FloatArray:
        """Sample the paths ``(p, steps + 1, n)`` of genes ``(p, k * n)`` (default ``m`` steps)."""
        steps = self.problem.steps if steps is None else steps
        matrix = sampling_matrix(self.k + 2, steps)
        path = np.einsum('sk,pkn->psn', matrix, self.knots(values))
        path[:, 0] = self.start
        path[:, -1] = self.goal
        return path

    def limit_excess(self, paths: FloatArray) -> FloatArray:
        """Sum the distances (rad) of samples ``(p, N, n)`` outside the limits, ``(p,)``."""
        over = np.maximum(paths - self.limits[:, 1], 0.0) + np.maximum(self.limits[:, 0] - paths,
                                                                        0.0)
        return np.sum(over, axis=(1, 2))

    def certify(self, paths: FloatArray) -> FloatArray:
        """
        Certify paths ``(p, N, n)`` at the check clearance from their ends, ``(p, N - 1)``.

        :func:`~trajga_ros.planning.joint_space.problem.certify_spans`: True only where
        certified; a chain stops at the first refusal from each end.
        """
        self.evaluations += len(paths)
        return np.asarray(certify_spans(self.robot, paths, self.problem.obstacles,
                                        self.check_clearance), dtype=bool)

    def quantise(self, values: FloatArray, bits: int) -> FloatArray:
        """
        Round genes ``(p, k * n)`` to the GA's ``bits``-bit grid, as its decoding gives them.

        ``x = Min + B (Max - Min) / (2^L - 1)`` (eq. 5) with ``B`` the nearest integer, computed
        as :func:`trajga_ros.ga.decode` does, so that the GA's own candidates hit the memo of
        :meth:`score`.
        """
        top = float((1 << bits) - 1)
        span = np.where(self.upper > self.lower, self.upper - self.lower, 1.0)
        integers = np.clip(np.rint((np.asarray(values, dtype=float) - self.lower) / span * top),
                           0, top)
        return self.lower + integers * ((self.upper - self.lower) / top)

    def score(self, values: FloatArray) -> tuple[FloatArray, FloatArray]:
        """
        Cost ``T`` (rad) and violation of genes ``(p, k * n)`` (module docstring), ``(p,)`` each.

        The GA's evaluator (:data:`trajga_ros.ga.cache.Evaluator`). Genes scored before are
        not scored again (a memo keyed by their bytes).
        """
        values = np.ascontiguousarray(np.asarray(values, dtype=float).reshape(-1, self.k * self.n))
        keys = [row.tobytes() for row in values]
        fresh = [i for i, key in enumerate(keys) if key not in self._memo]
        if fresh:
            cost, violation = self._score(values[fresh])
            for i, c, v in zip(fresh, cost, violation):
                self._memo[keys[i]] = (float(c), float(v))
        scored = np.array([self._memo[key] for key in keys]).reshape(-1, 2)
        return scored[:, 0], scored[:, 1]

    def _score(self, values: FloatArray) -> tuple[FloatArray, FloatArray]:
        paths = self.sample(values)
        cost = self.problem.cost(paths)
        excess = self.limit_excess(paths)
        violation = np.where(excess > 0, 1.0 + excess, 0.0)
        inside = np.flatnonzero(excess == 0)
        if len(inside):
            violation[inside] = np.mean(~self.certify(paths[inside]), axis=1)
        return cost, violation

    def dense(self, values: FloatArray) -> FloatArray:
        """Sample genes ``(k * n,)`` for the report: ``m * dense_factor + 1`` points ``(N, n)``."""
        return self.sample(values, self.problem.steps * self.problem.dense_factor)[0]

    def interior(self, values: FloatArray) -> FloatArray:
        """Interior points ``(k, n)`` of genes ``(k * n,)``."""
        return np.asarray(values, dtype=float).reshape(self.k, self.n)


def densify(path: FloatArray, factor: int) -> FloatArray:
    """Split every segment of a polyline ``(N, n)`` into ``factor`` equal ones (same motion)."""
    path = np.asarray(path, dtype=float)
    if factor <= 1 or len(path) < 2:
        return path.copy()
    s = np.arange(factor) / factor
    pieces = path[:-1, None, :] + s[None, :, None] * np.diff(path, axis=0)[:, None, :]
    return np.concatenate([pieces.reshape(-1, path.shape[1]), path[-1:]])
