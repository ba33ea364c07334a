"""
The planner of Tian & Collins (2004): a GA over the interior points of a Hermite path.

The GA (:mod:`trajga_ros.ga`) searches the interior points of :class:`PathModel`'s paths. It
keeps an extra distance ``path_tolerance`` from the obstacles: the path finally reported is the
same Hermite curve sampled more densely (what a controller executes), which deviates from the
coarse polyline the GA scored by less than that. A result is reported feasible only once that
dense path has passed the continuous check itself, with the execution margin.

Beyond the paper, so that the planner neither fails nor refuses where a path exists:

- every configuration that reaches the start (joint 1 may reach it in several turns) is tried,
  the most promising first (the least ``T`` to a target, a lower bound), and the best plan kept;
- each attempt (:mod:`trajga_ros.planning.attempt`) seeds the GA with the straight joint motion
  and a coarse certified grid path, polishes its best, and reports the straight joint motion
  when it is collision-free (its ``T`` is the least of any path), or the grid's path when the
  GA's is much costlier;
- when no attempt finds a path, the joint space is searched directly
  (:mod:`trajga_ros.planning.fallback`): a certified path seeds the GA again, and is reported
  itself when the smooth model cannot follow it; otherwise the failure says whether no path
  exists (a proof, ``PlanResult.proven_infeasible``) or none was found within the budget.

**Two joints.** This module is part of the paper's task-space planner for the planar two-link
arm (:mod:`trajga_ros.robot.two_link`): it assumes two joints and that arm's geometry.
"""

from __future__ import annotations

import time
from typing import Callable, Collection

import numpy as np
from trajga_ros.core.objective import joint_weights
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import time_parameterise
from trajga_ros.ga import GAConfig, GAResult, PRESETS
from trajga_ros.planning.attempt import attempt, Candidate, Context, first_dense_feasible, follow
from trajga_ros.planning.fallback import JointSearch, search_joint_space
from trajga_ros.planning.model import PathModel
from trajga_ros.planning.problem import end_configurations, PlanningProblem
from trajga_ros.planning.result import PlanResult, success_note

__all__ = ['first_dense_feasible', 'plan']

#: Start and target closer than this fraction of the reach are the same point: a trivial plan.
SAME_POINT = 1e-9

_NOTES = {
    'straight_joint_motion': 'the straight joint motion is collision-free: no path has a '
                             'lower T',
    'seeded_ga': 'the GA found this path once seeded with a certified path of the joint-space '
                 'search',
    'joint_space_grid': 'this is a certified path of the joint-space grid, shortened (not a '
                        'Hermite curve): the GA found none, or one much costlier',
}


def plan(problem: PlanningProblem, config: GAConfig | str = 'default', *,
         should_stop: Callable[[], bool] | None = None,
         on_generation: Callable[[int, float, bool, float], None] | None = None,
         snapshot_generations: Collection[int] = (),
         joint_space_search: bool = True) -> PlanResult:
    """
    Plan a collision-free, time-parameterised trajectory for ``problem``.

    :param problem: the request.
    :param config: GA settings, or the name of a preset in :data:`PRESETS`.
    :param should_stop: polled once per generation (and during the joint-space search); True
        preempts the plan.
    :param on_generation: progress callback, see :func:`trajga_ros.ga.run_ga` (each GA run
        counts its generations from 1).
    :param snapshot_generations: generations after which to record the best end-effector path
        so far in ``PlanResult.snapshots`` (the paper's Fig. 9 shows 5, 100 and 500).
    :param joint_space_search: search the joint space at growing resolutions, and try to prove
        that no path exists, when no attempt finds a path (the default); False reports the
        attempts' verdict alone.
    :return: the result; never raises for an infeasible or invalid request.
    """
    started = time.perf_counter()
    config = PRESETS[config] if isinstance(config, str) else config
    seed = config.seed if config.seed is not None \
        else int(np.random.SeedSequence().generate_state(1)[0])
    config = config.with_overrides(seed=seed)
    deadline = started + config.max_planning_time
    result = PlanResult(Outcome.SUCCEEDED, seed=seed)
    outcome, reason, starts, targets = end_configurations(problem)
    if outcome is not Outcome.SUCCEEDED:
        return _finish(result, outcome, reason, started)
    arm = problem.arm
    if np.linalg.norm(problem.target - problem.start) < SAME_POINT * arm.outer_radius:
        return _report(result, problem, Candidate(starts[:1], problem.start[None, :], 0.0,
                                                  'trivial'), started)
    bounds = problem.search_bounds if problem.search_bounds is not None \
        else arm.workspace_bounds()
    box = (np.tile(bounds[:, 0], problem.interior_points),
           np.tile(bounds[:, 1], problem.interior_points))
    context = Context(problem, config, box, deadline, should_stop)
    lower_bounds = np.abs(starts[:, None, :] - targets[None, :, :]) @ joint_weights(problem.mu)
    best, ga = None, None
    # Every (start, target) pair of turns of joint 1, the least lower bound (the straight
    # joint motion's T) first; a pair whose bound is no better than the best plan is skipped.
    for pair in np.argsort(lower_bounds, axis=None, kind='stable'):
        index, which = np.unravel_index(pair, lower_bounds.shape)
        if best is not None and lower_bounds[index, which] >= best.cost:
            break
        if ga is not None and (time.perf_counter() > deadline or ga.stop_reason == 'cancelled'):
            break
        found, ga, model = attempt(context, starts[index], targets[which], on_generation,
                                   () if result.ga else snapshot_generations)
        if result.ga is None:
            result.ga = ga
            for generation, values in ga.snapshots.items():
                xy, _, _ = model.joint_paths(values[None, :], problem.steps)
                result.snapshots[generation] = xy[:, 0].T.copy()
        if found is not None and (best is None or found.cost < best.cost - 1e-12):
            best = found
    search = None
    if best is None and ga.stop_reason != 'cancelled' and joint_space_search \
            and time.perf_counter() < deadline:
        search = search_joint_space(problem, starts, targets, deadline=deadline,
                                    should_stop=should_stop)
        if search.found:
            best = follow(context, starts[search.grid.start], search.grid)
    if best is None:
        out_of_time = ga.stop_reason == 'time' or (joint_space_search and search is None)
        return _failure(result, ga, config, started, search, should_stop, out_of_time)
    return _report(result, problem, best, started)


def _failure(result: PlanResult, ga: GAResult, config: GAConfig, started: float,
             search: JointSearch | None = None,
             should_stop: Callable[[], bool] | None = None,
             out_of_time: bool = False) -> PlanResult:
    """No path: preempted, out of time, or no valid path (proven, or none found)."""
    result.ga = result.ga or ga
    if ga.stop_reason == 'cancelled' or (
            search is not None and search.stopped and should_stop is not None
            and should_stop()):
        return _finish(result, Outcome.PREEMPTED,
                       'preempted before a collision-free path was found', started)
    budget = f'max_planning_time {config.max_planning_time:g} s'
    if search is None and out_of_time:
        return _finish(result, Outcome.TIMED_OUT,
                       f'no collision-free path within {budget} ({ga.generations} '
                       f'generations)', started)
    if search is not None and search.stopped:
        return _finish(result, Outcome.TIMED_OUT,
                       f'no collision-free path within {budget} ({ga.generations} '
                       f'generations, then the joint-space search)', started)
    if ga.feasible:
        reason = ('the GA found coarse paths, but none passed the dense continuous '
                  'collision check')
    else:
        reason = (f'no collision-free path found in {ga.generations} generations '
                  f'({ga.evaluations} paths evaluated)')
    if search is not None:
        reason += f'; {search.reason()}'
        result.proven_infeasible = search.proven
    return _finish(result, Outcome.NO_VALID_PATH, reason, started)


def _report(result: PlanResult, problem: PlanningProblem, path: Candidate,
            started: float) -> PlanResult:
    """Fill in a success: the path, its cost, its trajectory and a note."""
    result.path_source = path.source
    result.joint_path = path.q
    result.ee_path = path.xy
    result.cost = path.cost
    if path.ga is not None:
        result.ga = path.ga
    result.interior_points = path.points if path.points is not None \
        else np.zeros((0, 2)) if path.values is None \
        else PathModel(problem, path.q[0]).interior_points(path.values)
    result.plan_time_s = time.perf_counter() - started
    timing_started = time.perf_counter()
    result.trajectory = time_parameterise(path.q, problem.max_velocity,
                                          problem.max_acceleration)
    result.timing_time_s = time.perf_counter() - timing_started
    result.note = success_note(_NOTES.get(path.source, ''), result.ga)
    result.outcome, result.reason = Outcome.SUCCEEDED, ''
    return result


def _finish(result: PlanResult, outcome: Outcome, reason: str, started: float) -> PlanResult:
    result.outcome = outcome
    result.reason = reason
    result.plan_time_s = time.perf_counter() - started
    if outcome is not Outcome.SUCCEEDED:
        result.joint_path = np.zeros((0, 2))
        result.ee_path = np.zeros((0, 2))
        result.trajectory = None
    return result
