"""
The path model: what a GA candidate means for one planning problem, and its score.

A candidate is ``k`` interior points ``(x, y)``; the end-effector path is the Hermite curve
through start, interior points and target (:func:`trajga_ros.core.hermite.sample_path`), sampled
at ``m`` steps; the inverse kinematics gives the joint path, scored by ``T`` (eq. 6, 7). A
candidate is feasible when every sample is reachable within the joint limits and every step
passes the continuous collision check
(:func:`trajga_ros.robot.two_link.collision.interval_safety_axis_first`; long steps are halved, see
:func:`subdivisions`). An end at (or near) the edge of the reach, the stretched or folded arm,
is left and reached along the circle about the base (:data:`FLAT_END_SINE`): there the joint
path of a curve with radial velocity is singular. Whole populations are scored at once, every
array with its coordinate or joint axis first.

When :func:`trajga_ros.fast.available`, :meth:`PathModel.evaluate` and
:meth:`PathModel.joint_paths` run the compiled kernels of :mod:`trajga_ros.fast` (the same
arithmetic, one candidate at a time); the numpy code here is the reference they are tested
against (``TRAJGA_NO_COMPILE=1`` selects it).

**Two joints.** This module is part of the paper's task-space planner for the planar two-link
arm (:mod:`trajga_ros.robot.two_link`): it assumes two joints and that arm's geometry.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros import fast
from trajga_ros.core.hermite import (
    end_tangent_weights,
    path_positions,
    sample_path,
    sampling_matrix,
)
from trajga_ros.core.objective import joint_motion_cost_axis_first, joint_weights
from trajga_ros.fast.interface import ScoreSpec
from trajga_ros.planning.problem import PlanningProblem
from trajga_ros.robot.two_link.collision import interval_safety_axis_first

FloatArray = NDArray[np.float64]

#: An end whose elbow angle is this close to 0 or pi (``|sin theta2|`` below it) is at the edge
#: of the reachable annulus, or near it: the path leaves (reaches) it along the circle about the
#: base (``flat_ends`` of :func:`trajga_ros.core.hermite.sample_path`).
FLAT_END_SINE = 0.1
#: Intervals the continuous check cannot certify are halved until a path has about this many
#: of them (:func:`subdivisions`): the certificate's slack grows with the square of a step, so
#: long steps (few samples) need it, and the paper's 40 steps do not.
CERTIFIED_STEPS = 32
#: From this clearance (a fraction of the reach: 4 cm for the paper's arm) the GA's check
#: rounds the links' ends (:func:`interval_safety_axis_first`'s second look); below, the square
#: ends cost at most 0.41 of the clearance and the look its time. The final check always looks.
ROUND_ENDS_CLEARANCE = 0.02


def subdivisions(steps: int) -> int:
    """Return how many times an interval of a path of ``steps`` steps may be halved (0..6)."""
    return int(min(6, max(0, math.ceil(math.log2(CERTIFIED_STEPS / steps)))))


class PathModel:
    """
    Scores candidate interior points for one problem, a whole population at a time.

    :param problem: the planning problem.
    :param q_start: joint angles (rad) at the start, where every joint path begins.
    :param path_space: the coordinates of the Hermite cubic, ``'cartesian'`` or ``'polar'``.
    :param q_target: joint angles (rad) at the target the paths must end at. Only a joint 1
        whose range spans a full turn reaches the target in several turns; a path that ends at
        another turn (its winding decides) is then invalid at its last sample. Default: any.
    """

    def __init__(self, problem: PlanningProblem, q_start: FloatArray,
                 path_space: str = 'cartesian', q_target: FloatArray | None = None) -> None:
        self.problem = problem
        self.path_space = path_space
        self.reference_radius = 0.5 * (problem.arm.outer_radius + problem.arm.inner_radius)
        # The inverse kinematics puts joint angles inside their limits; only a joint whose range
        # spans a full turn can have samples a whole turn apart that must be stitched together.
        span = problem.arm.joint_limits[:, 1] - problem.arm.joint_limits[:, 0]
        self.unwrap = bool(np.any(span >= 2.0 * np.pi))
        self.arm = problem.arm
        self.scene = problem.scene.relevant_to(problem.arm.outer_radius)
        self.weights = joint_weights(problem.mu, problem.arm.dof)
        self.q_start = np.asarray(q_start, dtype=float)
        self.q_target = None if q_target is None or not self.unwrap \
            else np.asarray(q_target, dtype=float)
        elbows = (self.q_start[1], problem.arm.inverse(problem.target)[1])
        #: Whether the GA's check rounds the links' ends (:data:`ROUND_ENDS_CLEARANCE`).
        self.rounds_ends = bool(self.scene.clearance
                                >= ROUND_ENDS_CLEARANCE * problem.arm.outer_radius)
        self.flat_ends = tuple(bool(abs(np.sin(angle)) < FLAT_END_SINE) for angle in elbows)
        #: Whether :meth:`evaluate` and :meth:`joint_paths` use the compiled kernels.
        self.compiled = fast.available()
        self._specs: dict[tuple[float, int], ScoreSpec] = {}

    def knots(self, values: ArrayLike) -> FloatArray:
        """
        Start, interior points and target, coordinate axis first: shape ``(2, n, k + 2)``.

        The interior points are visited in the order of their projection on the line from the
        start to the target. The paper's ``y = S(x)`` joins its knots in the order of ``x``;
        ordering them makes every permutation of a chromosome's points the same path, which
        shrinks the search space ``k!``-fold.
        """
        values = np.asarray(values, dtype=float)
        n = values.shape[0]
        x, y = values[:, 0::2], values[:, 1::2]
        direction = self.problem.target - self.problem.start
        # Stable: points of equal projection keep their order, as in the compiled kernels.
        order = np.argsort(x * direction[0] + y * direction[1], axis=1, kind='stable')
        rows = np.arange(n)[:, None]
        knots = np.empty((2, n, x.shape[1] + 2))
        knots[0, :, 1:-1] = x[rows, order]
        knots[1, :, 1:-1] = y[rows, order]
        knots[:, :, 0] = self.problem.start[:, None]
        knots[:, :, -1] = self.problem.target[:, None]
        return knots

    def interior_points(self, values: ArrayLike) -> FloatArray:
        """Return one candidate's interior points in the order the path visits them, ``(k, 2)``."""
        return self.knots(np.asarray(values, dtype=float)[None, :])[:, 0, 1:-1].T.copy()

    def joint_paths(self, values: ArrayLike, steps: int, with_xy: bool = True
                    ) -> tuple[FloatArray | None, FloatArray, NDArray[np.bool_]]:
        """
        End-effector and joint paths of candidates, and which samples are valid.

        :param values: interior points, shape ``(n, 2k)``.
        :param steps: steps sampled along each path.
        :param with_xy: False skips the end-effector positions (None then): the GA needs none.
        :return: ``(xy, q, valid)``, axis first: shapes ``(2, n, steps + 1)``,
            ``(dof, n, steps + 1)`` and ``(n, steps + 1)``; ``valid`` is False where a sample
            is unreachable (``q`` is NaN there) or outside the joint limits.
        """
        if self.compiled:
            samples, q, valid = fast.kernels().joint_paths(
                self._rows(values), *self.fast_spec(0.0, steps)[:4])
            return (path_positions(samples, self.path_space) if with_xy else None), q, valid
        samples = sample_path(self.knots(values), steps, self.path_space, self.reference_radius,
                              self.flat_ends)
        if self.path_space == 'polar':
            # The arm solves polar coordinates directly: no round trip through (x, y).
            q = self.arm.inverse_polar(*samples, snap=False)
        else:
            q = self.arm.inverse_axis_first(samples, snap=False)
        # Every path leaves the start configuration itself (snapped onto a limit it is on).
        q[..., 0] = self.q_start[:, None]
        xy = path_positions(samples, self.path_space) if with_xy else None
        reachable = ~np.isnan(q[0])
        if self.unwrap:
            # Unwrapping needs finite angles; the unreachable samples stay invalid below.
            q = np.unwrap(np.where(reachable, q, self.q_start[:, None, None]), axis=-1)
            # Every path starts at the start configuration, whatever shift the unwrap chose.
            q += self.q_start[:, None, None] - q[..., :1]
        valid = reachable & self.arm.within_limits_axis_first(q)
        if self.q_target is not None:
            valid[..., -1] &= np.abs(q[0, ..., -1] - self.q_target[0]) < np.pi
        return xy, q, valid

    def evaluate(self, values: ArrayLike, margin: float | None = None,
                 steps: int | None = None) -> tuple[FloatArray, FloatArray]:
        """
        Cost ``T`` (rad) and violation of every candidate (the GA's evaluator).

        The violation counts invalid samples plus steps that fail the continuous collision
        check; 0 means feasible.

        :param values: interior points, shape ``(n, 2k)``.
        :param margin: extra distance (m) from the obstacles; default ``path_tolerance``.
        :param steps: steps sampled along each path; default the problem's ``steps``.
        :return: ``(cost, violation)``, each of shape ``(n,)``.
        """
        margin = self.problem.path_tolerance if margin is None else margin
        if self.compiled:
            return fast.kernels().evaluate_population(
                self._rows(values), *self.fast_spec(margin, steps or self.problem.steps))
        _, q, valid = self.joint_paths(values, steps or self.problem.steps, with_xy=False)
        safe = interval_safety_axis_first(
            q, self.arm.link_lengths, self.scene, margin, subdivisions(q.shape[-1] - 1),
            second_look=self.rounds_ends)
        violation = np.sum(~valid, axis=-1) + np.sum(~safe, axis=-1)
        return joint_motion_cost_axis_first(q, self.weights), violation.astype(float)

    def certified(self, q: FloatArray, margin: float, depth: int,
                  second_look: bool = True) -> NDArray[np.bool_]:
        """
        Run the continuous check of joint paths against this model's scene (compiled if can).

        :param q: joint paths (rad), shape ``(2, n, steps + 1)``.
        :param margin: extra distance (m) from the obstacles.
        :param depth: how many times an interval may be halved (:func:`subdivisions`).
        :return: certified intervals, shape ``(n, steps)``
            (:func:`~trajga_ros.robot.two_link.collision.interval_safety_axis_first`).
        """
        if not self.compiled:
            return interval_safety_axis_first(q, self.arm.link_lengths, self.scene, margin,
                                              depth, second_look=second_look)
        *_, obstacles, radii = self.fast_spec(margin, 1)
        return fast.kernels().certify_paths(
            _kernel_array(q), _kernel_array(self.arm.link_lengths),
            obstacles, radii, float(self.scene.clearance), float(margin), int(depth),
            bool(second_look))

    def kernel_spec(self) -> ScoreSpec | None:
        """
        Return what the compiled GA scores candidates with: :meth:`evaluate`'s defaults.

        :return: :meth:`fast_spec` at ``path_tolerance`` and the problem's ``steps``; None when
            the model is not :attr:`compiled` (what :func:`trajga_ros.ga.run_ga` takes as its
            ``kernel``).
        """
        if not self.compiled:
            return None
        return self.fast_spec(self.problem.path_tolerance, self.problem.steps)

    def _rows(self, values: ArrayLike) -> FloatArray:
        """Return candidates as the kernels take them; refuse a shape other than ``(n, 2k)``."""
        values = np.asarray(values, dtype=float)
        genes = 2 * self.problem.interior_points
        if values.ndim != 2 or values.shape[1] != genes:
            raise ValueError(f'candidates must have shape (n, {genes}) (k = '
                             f'{self.problem.interior_points} interior points), got '
                             f'{values.shape}')
        return _kernel_array(values)

    def fast_spec(self, margin: float, steps: int) -> ScoreSpec:
        """
        Describe this model to the compiled kernels (:mod:`trajga_ros.fast.paths`).

        :param margin: extra distance (m) from the obstacles.
        :param steps: steps sampled along each path.
        :return: ``(weights, end_weights, fspec, ispec, obstacles, radii)``: the sampling
            matrix, the end tangents' weights, the float and integer constants, the obstacles
            near the arm (m) and their distances from the base (m); cached per arguments.
        """
        key = (float(margin), int(steps))
        if key not in self._specs:
            self._specs[key] = self._build_spec(*key)
        return self._specs[key]

    def _build_spec(self, margin: float, steps: int) -> ScoreSpec:
        from trajga_ros.fast import paths as layout
        knots = self.problem.interior_points + 2
        problem, arm = self.problem, self.arm
        (lower, upper), (lower2, upper2) = arm.joint_limits
        target = self.q_target if self.q_target is not None else np.zeros(2)
        fspec = np.zeros(layout.FSPEC_SIZE)
        fspec[:layout.FSPEC_SIZE] = [
            *problem.start, *problem.target, self.reference_radius, *arm.link_lengths,
            lower, upper, lower2, upper2, *self.q_start, *target, self.scene.clearance,
            margin, *self.weights]
        ispec = np.array([
            self.path_space == 'polar', self.flat_ends[0], self.flat_ends[1],
            arm.elbow == 'up', self.unwrap, self.q_target is not None,
            subdivisions(steps), self.rounds_ends, -np.pi <= lower and upper <= np.pi],
            dtype=np.int64)
        obstacles = _kernel_array(np.reshape(self.scene.obstacles, (-1, 2)))
        return ScoreSpec.checked(
            _kernel_array(sampling_matrix(knots, steps)),
            _kernel_array(end_tangent_weights(knots, steps)), fspec, ispec, obstacles,
            _kernel_array(np.hypot(obstacles[:, 0], obstacles[:, 1])), layout.FSPEC_SIZE,
            layout.ISPEC_SIZE)

    def values_along(self, q_path: ArrayLike) -> FloatArray:
        """
        Interior points on a joint path: a candidate that follows it (a seed for the GA).

        The ``k`` points are the end-effector positions at ``i / (k + 1)`` of the path's
        length in ``T`` (joint motion weighted as in the objective, plain joint motion when
        that is 0), ``i = 1 .. k``: knots equally spaced along it, as the sampled path has
        them.

        :param q_path: joint angles (rad), start to target, shape ``(n, dof)``.
        :return: the candidate, shape ``(2k,)``.
        """
        q_path = np.atleast_2d(np.asarray(q_path, dtype=float))
        k = self.problem.interior_points
        step = np.abs(np.diff(q_path, axis=0))
        length = np.concatenate([[0.0], np.cumsum(step @ self.weights + 1e-9 * step.sum(1))])
        where = length[-1] * np.arange(1, k + 1) / (k + 1)
        q = np.stack([np.interp(where, length, angle) for angle in q_path.T], axis=-1)
        return self.arm.forward(q).reshape(-1)


def _kernel_array(values: ArrayLike) -> FloatArray:
    """
    Return a C-contiguous, writable float64 array (a copy when needed).

    The kernels are compiled for exactly this type: a read-only or strided array would be
    another signature, compiled (seconds) inside the call that first passes one.
    """
    return np.require(values, dtype=np.float64, requirements=['C', 'W', 'A'])
