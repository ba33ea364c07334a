"""
The task-space path model of a planar chain: a Hermite path of the tip, the redundancy as genes.

This is Tian & Collins' (2004) own form, extended to ``n`` links. Two joints ``u < v`` (the
*pair*) are solved in closed form; the other ``n - 2`` joints are the redundancy. A candidate
holds, for each of ``k`` interior knots, the tip's position ``(x, y)`` (m) and the angles (rad)
of the ``n - 2`` free joints; for a position goal also the free joints' goal angles (its
configuration is free). With the start's and the goal's they are the knots of the parametric
Hermite cubic of :mod:`trajga_ros.core.hermite` (eq. 2, 8, 9, Catmull-Rom tangents, knot ``i`` at
``t = i``): one curve for the tip and one for the free joints, sampled at the same ``m + 1``
parameters (one matrix product for a population). At each sample the closed-form inverse
kinematics of :class:`~.geometry.PlanarChain` gives the pair's joints, on one branch all along,
unwrapped from the start (:func:`~.geometry.unwrap`). With ``absolute`` the pair is joints 1
and 2 and the redundancy is the absolute angles ``a_3 .. a_n`` of links 3 .. n instead (the
last link's orientation for three links; :meth:`~.geometry.PlanarChain.inverse_absolute`).

Score (the GA's evaluator): ``T = sum_i w_i sum_j |dq_ij|`` (eq. 6, 7) of the joint samples.
A candidate is infeasible with violation ``1 +`` the sum of how far (m) its samples leave the
annulus the pair reaches, how far (rad) they leave the joint limits and how far its last sample
is from a joint goal (other turns of a joint); otherwise the fraction of its straight joint
segments that ``robot.certify`` does not prove free with the clearance and margin.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.hermite import sampling_matrix
from trajga_ros.planning.joint_space.problem import JointSpaceProblem
from trajga_ros.planning.task_space_chain.geometry import PlanarChain, unwrap

FloatArray = NDArray[np.float64]

#: A last sample this close (rad) to a joint goal is the goal.
GOAL_TOLERANCE = 1e-6
#: Half-width (rad) beyond the ends' of the search range of an absolute link angle.
ANGLE_REACH = np.pi


class TaskSpaceModel:
    """
    Tip paths through ``k`` interior points with the redundancy, scored (module docstring).

    :param problem: the request (robot, obstacles, weights, steps, dense factor).
    :param chain: the robot as a planar chain.
    :param start: ``(n,)`` start configuration (rad).
    :param goal: ``(n,)`` goal configuration, or ``(2,)`` goal tip position (m) with the
        goal's redundancy free.
    :param pair: the joints ``u < v`` (0-based) solved in closed form.
    :param branch: their branch (+1 or -1) along the whole path
        (:meth:`~.geometry.PlanarChain.elbow`).
    :param check_clearance: distance (m) certified: the clearance plus the margin.
    :param interior_points: ``k`` (default the problem's).
    :param absolute: the redundancy is links 3 .. n's absolute angles (``pair`` must be
        ``(0, 1)``; ``branch`` is then the sign of
        :meth:`~.geometry.PlanarChain.link_elbow`).
    """

    def __init__(self, problem: JointSpaceProblem, chain: PlanarChain, start: FloatArray,
                 goal: FloatArray, pair: tuple[int, int], branch: float,
                 check_clearance: float, interior_points: int | None = None,
                 absolute: bool = False) -> None:
        self.problem, self.chain, self.branch = problem, chain, float(branch)
        self.pair = (int(pair[0]), int(pair[1]))
        self.absolute = bool(absolute)
        if self.absolute and self.pair != (0, 1):
            raise ValueError(f'absolute redundancy goes with the pair (0, 1), got {self.pair}')
        self.free = np.array([i for i in range(chain.n) if i not in self.pair], dtype=int)
        self.robot = problem.robot
        self.start = np.asarray(start, dtype=float)
        goal = np.asarray(goal, dtype=float)
        self.n, self.r = chain.n, chain.n - 2
        self.k = problem.interior_points if interior_points is None else int(interior_points)
        self.check_clearance = float(check_clearance)
        self.goal_q = goal if goal.shape == (self.n,) else None
        self.start_tip = chain.tip(self.start)
        self.limits = np.asarray(self.robot.joint_limits, dtype=float)
        self.start_angles = self.redundancy(self.start)
        if self.goal_q is not None:
            self.goal_tip, self.goal_angles = chain.tip(self.goal_q), self.redundancy(self.goal_q)
        else:
            self.goal_tip, self.goal_angles = goal[:2].copy(), None
        if not self.absolute:
            low, high = self.limits[self.free, 0], self.limits[self.free, 1]
        elif self.goal_angles is not None:
            low = np.minimum(self.start_angles, self.goal_angles) - ANGLE_REACH
            high = np.maximum(self.start_angles, self.goal_angles) + ANGLE_REACH
        else:
            low = self.start_angles - 1.5 * ANGLE_REACH
            high = self.start_angles + 1.5 * ANGLE_REACH
        self.free_low, self.free_high = low, high
        reach = chain.reach
        knot_low = np.concatenate([chain.origin - reach, low])
        knot_high = np.concatenate([chain.origin + reach, high])
        free = self.r if self.goal_q is None else 0
        self.lower = np.concatenate([np.tile(knot_low, self.k), low[:free]])
        self.upper = np.concatenate([np.tile(knot_high, self.k), high[:free]])
        self.evaluations = 0
        self._memo: dict[bytes, tuple[float, float]] = {}

    def redundancy(self, q: FloatArray) -> FloatArray:
        """Return the redundancy ``(..., n - 2)`` (rad) of configurations ``(..., n)``."""
        q = np.asarray(q, dtype=float)
        return self.chain.absolute(q)[..., 2:] if self.absolute else q[..., self.free]

    def solve(self, tip: FloatArray, redundancy: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Joints ``(..., n)`` (rad, up to turns) of tips ``(..., 2)`` and the excess (m)."""
        if self.absolute:
            return self.chain.inverse_absolute(tip, redundancy, self.branch)
        return self.chain.inverse(tip, redundancy, self.pair, self.branch)

    @property
    def genes(self) -> int:
        """Number of genes: ``k n`` (tip and free joints), plus ``n - 2`` for a position goal."""
        return len(self.lower)

    @property
    def lower_bound(self) -> float:
        """``T`` (rad) of the straight joint line to a joint goal (no path has less); else 0."""
        if self.goal_q is None:
            return 0.0
        return float(np.abs(self.goal_q - self.start) @ self.problem.weights)

    def genes_of(self, configurations: FloatArray, goal: FloatArray | None = None) -> FloatArray:
        """
        Genes of interior knots placed at configurations ``(k, n)`` (their tips, free joints).

        :param goal: for a position goal, the goal configuration whose free joints are the
            last genes (default: the start's).
        """
        configurations = np.asarray(configurations, dtype=float).reshape(self.k, self.n)
        knots = np.concatenate([self.chain.tip(configurations),
                                self.redundancy(configurations)], axis=1)
        tail = np.zeros(0) if self.goal_q is not None else (
            self.start_angles if goal is None else self.redundancy(goal))
        return np.clip(np.concatenate([knots.reshape(-1), tail]), self.lower, self.upper)

    def knots(self, values: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Tip knots ``(p, k + 2, 2)`` (m) and free-joint knots ``(p, k + 2, n - 2)`` (rad)."""
        values = np.asarray(values, dtype=float).reshape(-1, self.genes)
        p, width = len(values), 2 + self.r
        inner = values[:, :self.k * width].reshape(p, self.k, width)
        goal_angles = values[:, self.k * width:] if self.goal_q is None else \
            np.broadcast_to(self.goal_angles, (p, self.r))
        tips = np.concatenate([np.broadcast_to(self.start_tip, (p, 1, 2)), inner[:, :, :2],
                               np.broadcast_to(self.goal_tip, (p, 1, 2))], axis=1)
        angles = np.concatenate([np.broadcast_to(self.start_angles, (p, 1, self.r)),
                                 inner[:, :, 2:], goal_angles[:, None, :]], axis=1)
        return tips, angles

    def joint_paths(self, values: FloatArray, steps: int | None = None
                    ) -> tuple[FloatArray, FloatArray]:
        """
        Joint samples ``(p, steps + 1, n)`` (rad) of genes ``(p, genes)``, and their excess.

        :return: the paths and, per candidate, the sum (m + rad) of how far its samples are out
            of reach, its samples outside the joint limits and its end from a joint goal.
        """
        steps = self.problem.steps if steps is None else int(steps)
        tips, angles = self.knots(values)
        matrix = sampling_matrix(self.k + 2, steps)
        tip_samples = np.einsum('sk,pkd->psd', matrix, tips)
        angle_samples = np.einsum('sk,pkd->psd', matrix, angles)
        raw, out = self.solve(tip_samples, angle_samples)
        paths = unwrap(raw, self.start)
        excess = np.sum(out, axis=1)
        if self.goal_q is not None:
            miss = np.max(np.abs(paths[:, -1] - self.goal_q), axis=1)
            hit = miss <= GOAL_TOLERANCE
            paths[hit, -1] = self.goal_q
            excess += np.where(hit, 0.0, miss)
        over = np.maximum(paths - self.limits[:, 1], 0.0) + np.maximum(self.limits[:, 0] - paths,
                                                                        0.0)
        return paths, excess + np.sum(over, axis=(1, 2))

    def certify(self, paths: FloatArray) -> FloatArray:
        """Certify joint paths ``(p, N, n)`` at the check clearance: ``(p, N - 1)`` bool."""
        self.evaluations += len(paths)
        return np.asarray(self.robot.certify(paths, self.problem.obstacles,
                                             self.check_clearance), dtype=bool)

    def costs(self, values: FloatArray) -> tuple[FloatArray, FloatArray]:
        """``T`` (rad) and the excess of :meth:`joint_paths` of genes, no certificate, ``(p,)``."""
        paths, excess = self.joint_paths(values)
        return self.problem.cost(paths), excess

    def score(self, values: FloatArray) -> tuple[FloatArray, FloatArray]:
        """
        Cost ``T`` (rad) and violation of genes ``(p, genes)`` (module docstring), ``(p,)`` each.

        The GA's evaluator (:data:`trajga_ros.ga.cache.Evaluator`); genes scored before are
        looked up (a memo keyed by their bytes).
        """
        values = np.ascontiguousarray(np.asarray(values, dtype=float).reshape(-1, self.genes))
        keys = [row.tobytes() for row in values]
        fresh = [i for i, key in enumerate(keys) if key not in self._memo]
        if fresh:
            paths, excess = self.joint_paths(values[fresh])
            cost = self.problem.cost(paths)
            violation = np.where(excess > 0, 1.0 + excess, 0.0)
            inside = np.flatnonzero(excess == 0)
            if len(inside):
                violation[inside] = np.mean(~self.certify(paths[inside]), axis=1)
            for i, c, v in zip(fresh, cost, violation):
                self._memo[keys[i]] = (float(c), float(v))
        scored = np.array([self._memo[key] for key in keys]).reshape(-1, 2)
        return scored[:, 0], scored[:, 1]

    def quantise(self, values: FloatArray, bits: int) -> FloatArray:
        """Round genes ``(p, genes)`` to the GA's ``bits``-bit grid (eq. 5), as it decodes them."""
        top = float((1 << bits) - 1)
        span = np.where(self.upper > self.lower, self.upper - self.lower, 1.0)
        integers = np.clip(np.rint((np.asarray(values, dtype=float) - self.lower) / span * top),
                           0, top)
        return self.lower + integers * ((self.upper - self.lower) / top)

    def dense(self, values: FloatArray) -> FloatArray:
        """Sample genes ``(genes,)`` for the report: ``(m * dense_factor + 1, n)`` (rad)."""
        steps = self.problem.steps * self.problem.dense_factor
        return self.joint_paths(np.asarray(values)[None, :], steps)[0][0]

    def interior(self, values: FloatArray) -> FloatArray:
        """Return the configurations ``(k, n)`` (rad) at the interior knots of genes."""
        steps = self.problem.steps * self.problem.dense_factor * (self.k + 1)
        path = self.joint_paths(np.asarray(values)[None, :], steps)[0][0]
        return path[np.arange(1, self.k + 1) * (len(path) - 1) // (self.k + 1)]
