"""
The planner of Tian & Collins (2004): a GA over the interior points of a Hermite path.

The GA (:mod:`trajga_ros.ga`) searches the interior points of :class:`PathModel`'s paths. It
keeps an extra distance ``path_tolerance`` from the obstacles: the path finally reported is the
same Hermite curve sampled more densely (what a controller executes), which deviates from the
coarse polyline the GA scored by less than that. A result is reported feasible only once that
dense path has passed the continuous check itself, with :data:`EXECUTION_MARGIN`.
"""

from __future__ import annotations

import time
from typing import Callable, Collection

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.collision import interval_safety_axis_first
from trajga_ros.core.objective import joint_motion_cost_axis_first
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import time_parameterise
from trajga_ros.ga import GAConfig, PRESETS, run_ga
from trajga_ros.planning.model import PathModel
from trajga_ros.planning.problem import check_endpoint, EXECUTION_MARGIN, PlanningProblem
from trajga_ros.planning.result import PlanResult

FloatArray = NDArray[np.float64]


def plan(problem: PlanningProblem, config: GAConfig | str = 'default', *,
         should_stop: Callable[[], bool] | None = None,
         on_generation: Callable[[int, float, bool, float], None] | None = None,
         snapshot_generations: Collection[int] = ()) -> PlanResult:
    """
    Plan a collision-free, time-parameterised trajectory for ``problem``.

    :param problem: the request.
    :param config: GA settings, or the name of a preset in :data:`PRESETS`.
    :param should_stop: polled once per generation; True preempts the plan.
    :param on_generation: progress callback, see :func:`trajga_ros.ga.run_ga`.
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
    result.ga = ga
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
    result.cost = float(joint_motion_cost_axis_first(q.T, model.weights))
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
