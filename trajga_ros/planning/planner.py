"""
The planner of Tian & Collins (2004): a GA over the interior points of a Hermite path.

A candidate is ``k`` interior points ``(x, y)``; the end-effector path is the Hermite curve
through start, interior points and target (:mod:`trajga_ros.core.hermite`), sampled at ``steps``
steps; the inverse kinematics gives the joint path, scored by ``T`` (eq. 6, 7). A candidate is
feasible when every sample is reachable within the joint limits and every step passes the
continuous collision check (:mod:`trajga_ros.core.collision`). The GA keeps an extra distance
``path_tolerance`` from the obstacles: the path finally reported is the same Hermite curve
sampled more densely (what a controller executes), which deviates from the coarse polyline
the GA scored by less than that. A result is reported feasible only once that dense path has
passed the continuous check itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math
import time
from typing import Callable, Collection

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.core.collision import in_collision, interval_safety_axis_first, Scene
from trajga_ros.core.hermite import sample_curve, to_polar
from trajga_ros.core.kinematics import TwoLinkArm
from trajga_ros.core.objective import (
    joint_motion_cost,
    joint_motion_cost_axis_first,
    joint_weights,
)
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import time_parameterise, Trajectory
from trajga_ros.ga import GAConfig, PRESETS, run_ga

FloatArray = NDArray[np.float64]

#: Extra distance (m) from the obstacles in the final, dense check. A controller interpolates
#: between the trajectory's points with splines, not straight lines: on the paper's cases that
#: strays up to 0.5 mm (end-effector) from the checked polyline; this margin covers it.
EXECUTION_MARGIN = 1e-3


@dataclass(frozen=True)
class PlanningProblem:
    """
    One planning request: an arm, a scene, a start and a target for the end-effector.

    :param arm: the arm model.
    :param scene: point obstacles and clearance.
    :param start: end-effector start (m), shape ``(2,)``.
    :param target: end-effector target (m), shape ``(2,)``.
    :param mu: weight of joint 1 in ``T`` (eq. 6).
    :param interior_points: number ``k >= 0`` of interior points searched.
    :param steps: number ``m`` of steps the GA samples along a path.
    :param dense_factor: the reported path has ``steps * dense_factor`` steps.
    :param path_tolerance: extra distance (m) from obstacles while the GA scores coarse paths,
        so that the dense path reported later still keeps :data:`EXECUTION_MARGIN` (m).
    :param max_velocity: joint velocity limits (rad/s) for the trajectory.
    :param max_acceleration: joint acceleration limits (rad/s^2) for the trajectory.
    :param search_bounds: ``[[x_min, x_max], [y_min, y_max]]`` (m) of the interior points
        (eq. 5's Min and Max); default: the bounding box of the reachable workspace.
    """

    arm: TwoLinkArm
    scene: Scene
    start: FloatArray
    target: FloatArray
    mu: float = 0.5
    interior_points: int = 2
    steps: int = 40
    dense_factor: int = 4
    path_tolerance: float = 0.002
    max_velocity: FloatArray = field(default_factory=lambda: np.array([1.0, 1.0]))
    max_acceleration: FloatArray = field(default_factory=lambda: np.array([2.0, 2.0]))
    search_bounds: FloatArray | None = None

    def __post_init__(self) -> None:
        for name in ('start', 'target'):
            value = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if value.shape != (2,):
                raise ValueError(f'{name} must be an (x, y) pair, got {value.tolist()}')
            object.__setattr__(self, name, value)
        joint_weights(self.mu)
        if not isinstance(self.interior_points, int) or self.interior_points < 0:
            raise ValueError(f'interior_points must be an integer >= 0, '
                             f'got {self.interior_points!r}')
        if not isinstance(self.steps, int) or self.steps < 1:
            raise ValueError(f'steps must be an integer >= 1, got {self.steps!r}')
        if not isinstance(self.dense_factor, int) or self.dense_factor < 1:
            raise ValueError(f'dense_factor must be an integer >= 1, got {self.dense_factor!r}')
        if not math.isfinite(self.path_tolerance) or self.path_tolerance < 0:
            raise ValueError(f'path_tolerance must be >= 0 m, got {self.path_tolerance}')
        for name in ('max_velocity', 'max_acceleration'):
            value = np.broadcast_to(np.asarray(getattr(self, name), dtype=float),
                                    (self.arm.dof,)).copy()
            if not np.all(np.isfinite(value)) or np.any(value <= 0):
                raise ValueError(f'{name} must be positive for every joint, got {value}')
            object.__setattr__(self, name, value)
        if self.search_bounds is not None:
            bounds = np.asarray(self.search_bounds, dtype=float)
            if bounds.shape != (2, 2) or not np.all(np.isfinite(bounds)) \
                    or np.any(bounds[:, 0] >= bounds[:, 1]):
                raise ValueError('search_bounds must be [[x_min, x_max], [y_min, y_max]] '
                                 'with min < max')
            object.__setattr__(self, 'search_bounds', bounds)


@dataclass
class PlanResult:
    """
    What a planning request produced. Angles in radians, lengths in metres, times in seconds.

    :ivar outcome: how the request ended.
    :ivar reason: a human-readable reason, empty on success.
    :ivar cost: ``T`` of the reported joint path (rad), inf when there is none.
    :ivar joint_path: joint angles from start to target, shape ``(n, dof)``, collision-free
        when executed piecewise linearly; empty when infeasible.
    :ivar ee_path: end-effector positions of the joint path, shape ``(n, 2)``.
    :ivar interior_points: the interior points of the best candidate, shape ``(k, 2)``.
    :ivar trajectory: the time-parameterised joint path (None when infeasible).
    :ivar note: a remark on a success, e.g. that the time budget ended the search early.
    :ivar snapshots: best end-effector path so far (``(steps + 1, 2)``, m) after the
        generations asked for.
    :ivar best_history: best feasible T so far (rad) after each generation, inf before any.
    :ivar mean_history: mean T (rad) of each generation's feasible individuals (nan if none).
    :ivar feasible_history: fraction of feasible individuals in each generation.
    """

    outcome: Outcome
    reason: str = ''
    cost: float = math.inf
    joint_path: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    ee_path: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    interior_points: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    trajectory: Trajectory | None = None
    note: str = ''
    snapshots: dict[int, FloatArray] = field(default_factory=dict)
    best_history: list[float] = field(default_factory=list)
    mean_history: list[float] = field(default_factory=list)
    feasible_history: list[float] = field(default_factory=list)
    generations: int = 0
    evaluations: int = 0
    unique_evaluations: int = 0
    stop_reason: str = ''
    plan_time_s: float = 0.0
    timing_time_s: float = 0.0
    seed: int | None = None

    @property
    def feasible(self) -> bool:
        """True when a collision-free path was found."""
        return self.outcome is Outcome.SUCCEEDED

    @property
    def cost_deg(self) -> float:
        """``T`` in degrees."""
        return math.degrees(self.cost)


class PathModel:
    """
    Scores candidate interior points for one problem, a whole population at a time.

    :param problem: the planning problem.
    :param q_start: joint angles (rad) at the start, where every joint path begins.
    """

    def __init__(self, problem: PlanningProblem, q_start: FloatArray,
                 path_space: str = 'cartesian') -> None:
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
        order = np.argsort(x * direction[0] + y * direction[1], axis=1)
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
        knots = self.knots(values)
        if self.path_space == 'polar':
            # The arm solves polar coordinates directly: no round trip through (x, y).
            scaled_psi, rho = sample_curve(to_polar(knots, self.reference_radius), steps)
            psi = scaled_psi / self.reference_radius
            q = self.arm.inverse_polar(psi, rho)
            xy = np.stack([rho * np.cos(psi), rho * np.sin(psi)]) if with_xy else None
        else:
            xy = sample_curve(knots, steps)
            q = self.arm.inverse_axis_first(xy)
        reachable = ~np.isnan(q[0])
        if self.unwrap:
            # Unwrapping needs finite angles; the unreachable samples stay invalid below.
            q = np.unwrap(np.where(reachable, q, self.q_start[:, None, None]), axis=-1)
            # Every path starts at the start configuration, whatever shift the unwrap chose.
            q += self.q_start[:, None, None] - q[..., :1]
        valid = reachable & self.arm.within_limits_axis_first(q)
        return xy, q, valid

    def evaluate(self, values: ArrayLike, margin: float | None = None,
                 steps: int | None = None) -> tuple[FloatArray, FloatArray]:
        """
        Cost ``T`` (rad) and violation of every candidate (the GA's :data:`Evaluator`).

        The violation counts invalid samples plus steps that fail the continuous collision
        check; 0 means feasible.
        """
        margin = self.problem.path_tolerance if margin is None else margin
        _, q, valid = self.joint_paths(values, steps or self.problem.steps, with_xy=False)
        safe = interval_safety_axis_first(q, self.arm.link_lengths, self.scene, margin)
        violation = np.sum(~valid, axis=-1) + np.sum(~safe, axis=-1)
        return joint_motion_cost_axis_first(q, self.weights), violation.astype(float)


def check_endpoint(arm: TwoLinkArm, scene: Scene, xy: FloatArray, which: str,
                   margin: float = 0.0) -> tuple[Outcome, str, FloatArray | None]:
    """
    Validate a start or target: finite, reachable within the limits, not in collision.

    :param which: ``'start'`` or ``'target'`` (names the outcome and the message).
    :param margin: extra distance (m) the planner keeps beyond the clearance: an end closer
        than that could never be left or reached by a path the planner accepts.
    :return: ``(outcome, reason, joint angles)``; the outcome is SUCCEEDED when valid.
    """
    is_start = which == 'start'
    if not np.all(np.isfinite(xy)):
        return Outcome.INVALID_INPUT, f'{which} {xy.tolist()} is not finite', None
    q = arm.inverse(xy)
    unreachable = Outcome.START_UNREACHABLE if is_start else Outcome.GOAL_UNREACHABLE
    radius = float(np.hypot(*xy))
    if np.isnan(q).any():
        return unreachable, (f'{which} ({xy[0]:.3f}, {xy[1]:.3f}) is {radius:.3f} m from the '
                             f'base, outside the reachable annulus [{arm.inner_radius:.3f}, '
                             f'{arm.outer_radius:.3f}] m'), None
    if not arm.within_limits(q):
        return unreachable, (f'{which} ({xy[0]:.3f}, {xy[1]:.3f}) needs joint angles '
                             f'{np.degrees(q).round(1).tolist()} deg, outside the joint '
                             f'limits'), None
    if in_collision(q, arm.link_lengths, Scene(scene.obstacles, scene.clearance + margin)):
        outcome = Outcome.START_IN_COLLISION if is_start else Outcome.GOAL_IN_COLLISION
        extra = f' plus the planning margin {margin * 1000:.0f} mm' if margin else ''
        return outcome, (f'{which} ({xy[0]:.3f}, {xy[1]:.3f}) puts the arm within the '
                         f'clearance {scene.clearance:.3f} m{extra} of an obstacle'), None
    return Outcome.SUCCEEDED, '', q


def plan(problem: PlanningProblem, config: GAConfig | str = 'default', *,
         should_stop: Callable[[], bool] | None = None,
         on_generation: Callable[[int, float, bool, float], None] | None = None,
         snapshot_generations: Collection[int] = ()) -> PlanResult:
    """
    Plan a collision-free, time-parameterised trajectory for ``problem``.

    :param problem: the request.
    :param config: GA settings, or the name of a preset in :data:`PRESETS`.
    :param should_stop: polled once per generation; True preempts the plan.
    :param on_generation: progress callback, see :func:`trajga_ros.ga.engine.run_ga`.
    :param snapshot_generations: generations after which to record the best end-effector path
        so far in ``PlanResult.snapshots`` (the paper's Fig. 9 shows 5, 100 and 500).
    :return: the result; never raises for an infeasible or invalid request.
    """
    started = time.perf_counter()
    config = PRESETS[config] if isinstance(config, str) else config
    seed = config.seed if config.seed is not None \
        else int(np.random.SeedSequence().generate_state(1)[0])
    result = PlanResult(Outcome.SUCCEEDED, seed=seed)
    arm, scene = problem.arm, problem.scene

    q_ends = []
    for which, xy in (('start', problem.start), ('target', problem.target)):
        margin = max(problem.path_tolerance, EXECUTION_MARGIN)
        outcome, reason, q = check_endpoint(arm, scene, xy, which, margin)
        if outcome is not Outcome.SUCCEEDED:
            return _finish(result, outcome, reason, started)
        q_ends.append(q)
    model = PathModel(problem, q_ends[0], config.path_space)
    k = problem.interior_points
    if np.linalg.norm(problem.target - problem.start) < 1e-9:
        return _trivial(result, problem, q_ends[0], started)

    bounds = problem.search_bounds if problem.search_bounds is not None \
        else arm.workspace_bounds()
    lower = np.tile(bounds[:, 0], k)
    upper = np.tile(bounds[:, 1], k)
    ga = run_ga(model.evaluate, lower, upper, config.with_overrides(seed=seed),
                should_stop=should_stop, on_generation=on_generation,
                snapshot_generations=snapshot_generations)
    result.best_history = ga.best_history
    result.mean_history = ga.mean_history
    result.feasible_history = ga.feasible_history
    result.generations = ga.generations
    result.evaluations = ga.evaluations
    result.unique_evaluations = ga.unique_evaluations
    result.stop_reason = ga.stop_reason
    result.interior_points = model.interior_points(ga.best)
    for generation, values in ga.snapshots.items():
        xy, _, _ = model.joint_paths(values[None, :], problem.steps)
        result.snapshots[generation] = xy[:, 0].T.copy()

    chosen = first_dense_feasible(model, ga.candidates[ga.candidate_violations == 0])
    if chosen is None:
        if ga.stop_reason == 'cancelled':
            return _finish(result, Outcome.PREEMPTED,
                           'preempted before a collision-free path was found', started)
        if ga.stop_reason == 'time':
            return _finish(result, Outcome.TIMED_OUT,
                           f'no collision-free path within max_planning_time '
                           f'{config.max_planning_time:g} s ({ga.generations} generations)',
                           started)
        if ga.feasible:
            reason = ('the GA found coarse paths, but none passed the dense continuous '
                      'collision check')
        else:
            reason = (f'no collision-free path found in {ga.generations} generations '
                      f'({ga.evaluations} paths evaluated)')
        return _finish(result, Outcome.NO_VALID_PATH, reason, started)

    values, xy, q = chosen
    result.interior_points = model.interior_points(values)
    result.joint_path = q
    result.ee_path = xy
    result.cost = float(joint_motion_cost(q, model.weights))
    result.plan_time_s = time.perf_counter() - started
    timing_started = time.perf_counter()
    result.trajectory = time_parameterise(q, problem.max_velocity, problem.max_acceleration)
    result.timing_time_s = time.perf_counter() - timing_started
    if ga.stop_reason in ('time', 'cancelled'):
        why = 'time budget reached' if ga.stop_reason == 'time' else 'preempted'
        result.note = f'stopped early ({why}); this is the best collision-free path found so far'
    return result


def first_dense_feasible(model: PathModel, candidates: FloatArray
                         ) -> tuple[FloatArray, FloatArray, FloatArray] | None:
    """
    Find the first candidate whose dense path passes every check, with that path.

    The candidates are checked one at a time, best first: the best one passes almost always,
    and with thousands of obstacles each check is costly.

    :param model: the path model of the problem.
    :param candidates: interior points, best first, shape ``(c, 2k)``.
    :return: ``(values, ee_path (n, 2), joint_path (n, dof))``, or None when none passes.
    """
    problem = model.problem
    for values in np.asarray(candidates, dtype=float):
        xy, q, valid = model.joint_paths(values[None, :], problem.steps * problem.dense_factor)
        safe = interval_safety_axis_first(q, model.arm.link_lengths, model.scene,
                                          EXECUTION_MARGIN)
        if valid.all() and safe.all():
            return values, xy[:, 0].T.copy(), q[:, 0].T.copy()
    return None


def _trivial(result: PlanResult, problem: PlanningProblem, q_start: FloatArray,
             started: float) -> PlanResult:
    """Start and target coincide: the plan is to stay."""
    result.joint_path = q_start[None, :].copy()
    result.ee_path = problem.start[None, :].copy()
    result.interior_points = np.zeros((0, 2))
    result.cost = 0.0
    result.trajectory = time_parameterise(result.joint_path, problem.max_velocity,
                                          problem.max_acceleration)
    result.stop_reason = 'trivial'
    result.reason = ''
    return _finish(result, Outcome.SUCCEEDED, '', started)


def _finish(result: PlanResult, outcome: Outcome, reason: str, started: float) -> PlanResult:
    result.outcome = outcome
    result.reason = reason
    result.plan_time_s = time.perf_counter() - started
    if outcome is not Outcome.SUCCEEDED:
        result.joint_path = np.zeros((0, 2))
        result.ee_path = np.zeros((0, 2))
        result.trajectory = None
    return result
