"""
One attempt of the planner: a start and a target configuration, and the paths tried between them.

:func:`attempt` runs, for one pair of configurations (a turn of joint 1 at each end):

1. a coarse certified grid (:data:`COARSE_NODES` nodes, :mod:`trajga_ros.planning.cspace`;
   up to :data:`MANY_OBSTACLES` obstacles): a seed for the GA, a yardstick for its result;
2. with more than :data:`STAGED_POINTS` interior points, a GA with that many first, whose path
   seeds the GA asked for (and is reported when it is the cheaper: the GA of many points then
   never ends worse than the GA of few);
3. the GA (:mod:`trajga_ros.ga`), its first population seeded with interior points along the
   straight joint motion and along the paths above; its best candidate polished
   (:mod:`trajga_ros.planning.refine`, up to :data:`MANY_OBSTACLES` obstacles) and every
   candidate checked densely, best first;
4. the straight joint motion, reported whenever it is collision-free (its ``T`` is the least of
   any path); and the coarse grid's path, searched again on a grid four times as fine and
   reported when the GA's is more than :data:`GRID_PREFERENCE` times costlier, or missing.

With a ``memetic`` configuration (the ``default`` preset) the same steps are ordered so that
no work is done that cannot pay:

1. the straight joint motion first: when it is collision-free it is the plan (no path has a
   lower ``T``), and the GA runs one generation only (its record);
2. the GA's first population is seeded with the best of the straight joint motion's detours
   (:func:`trajga_ros.planning.memetic.seed_pool`), all scored in one call;
3. the coarse grid runs only where it pays: up front where the smooth model is weak
   (:func:`~trajga_ros.planning.memetic.smooth_model_is_weak`), and when the GA finds nothing
   feasible, its path then seeding a second GA (a restart);
4. the best few feasible candidates are polished together
   (:func:`~trajga_ros.planning.memetic.polish_best`), each stopping once its steps stop
   paying.

:func:`follow` is the same for a path the joint-space search found (:mod:`.fallback`). No step
after the GA depends on the clock, so a plan cut short by its budget is what its GA's
generations give.

**Two joints.** This module is part of the paper's task-space planner for the planar two-link
arm (:mod:`trajga_ros.robot.two_link`): it assumes two joints and that arm's geometry.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import time
from typing import Callable, Collection

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.objective import joint_motion_cost_axis_first, joint_weights
from trajga_ros.ga import GAConfig, GAResult, run_ga
from trajga_ros.planning import cspace, joint_paths, memetic
from trajga_ros.planning.model import PathModel, subdivisions
from trajga_ros.planning.problem import PlanningProblem
from trajga_ros.planning.refine import refine

FloatArray = NDArray[np.float64]
Progress = Callable[[int, float, bool, float], None]

#: Polish the GA's best interior points (:mod:`trajga_ros.planning.refine`).
REFINE = True
#: Nodes of the coarse grid searched next to the GA; 0: none.
COARSE_NODES = 8000
#: The coarse grid and the refinement are skipped beyond this many obstacles within reach:
#: neither watches the clock, and their cost grows with the obstacles (the grid's some 10 ms
#: for a few are 0.2 s for 200; 30 refinement steps with 10,000 are seconds). The joint-space
#: search still follows a GA that finds nothing.
MANY_OBSTACLES = 64
#: A grid path is reported instead of the smooth one when it is this many times cheaper.
GRID_PREFERENCE = 1.05
#: The most nodes of the finer grid a reported grid path is searched again on.
FINER_GRID_NODES = 128_000
#: Above this many interior points, a GA with this many runs first and seeds the GA asked for
#: (one constant with the memetic pipeline's, which is weaker there).
STAGED_POINTS = memetic.STAGED_POINTS


@dataclass
class Candidate:
    """A reportable joint path (rad, dense), its ``T`` and where it came from."""

    q: FloatArray
    xy: FloatArray
    cost: float
    source: str
    values: FloatArray | None = None
    ga: GAResult | None = None
    #: The interior points in the order the path visits them, ``(k, 2)``, when from the GA.
    points: FloatArray | None = None


@dataclass(frozen=True)
class Context:
    """What every attempt of one plan shares: the request, the GA, the budget, the box."""

    problem: PlanningProblem
    config: GAConfig
    box: tuple[FloatArray, FloatArray]
    deadline: float
    should_stop: Callable[[], bool] | None = None


def attempt(context: Context, q_start: FloatArray, q_target: FloatArray,
            on_generation: Progress | None = None, snapshots: Collection[int] = ()
            ) -> tuple[Candidate | None, GAResult, PathModel]:
    """
    Plan between two configurations (the module docstring).

    :return: the best candidate (None when none passes), the main GA's run and its model
        (a run of one generation when the memetic search reports the free straight joint
        motion).
    """
    problem, config = context.problem, context.config
    is_memetic = config.memetic
    model = PathModel(problem, q_start, config.path_space, q_target)
    # Memetic: the straight joint motion first; when it is free (its T is the least of any
    # path) the GA runs one generation only, for the record (unless its snapshots are asked
    # for). The others check it after the GA, as before.
    free = straight(problem, q_start, q_target, model) if is_memetic else None
    if free is not None and not snapshots:
        return free, run_within(context, model, context.box,
                                [model.values_along(free.q[[0, -1]])], on_generation,
                                generations=1), model
    paths = [np.stack([q_start, q_target])]
    coarse = coarse_grid(context, model, q_start, q_target) \
        if not is_memetic or memetic.smooth_model_is_weak(model, q_start, q_target) else None
    detours = np.array(joint_paths.detours(problem, q_start, q_target)) if is_memetic else None
    if coarse is not None:
        paths.append(coarse.path)
    fewer = None
    if problem.interior_points > STAGED_POINTS:
        staged = PathModel(dataclasses.replace(problem, interior_points=STAGED_POINTS),
                           q_start, config.path_space, q_target)
        box = tuple(side[:2 * STAGED_POINTS] for side in context.box)
        ga = run_within(context, staged, box, memetic.seed_pool(staged, paths, detours))
        fewer = from_ga(staged, ga, 'ga', box, config)
        if fewer is not None:
            paths.append(fewer.q)
    seeds = memetic.seed_pool(model, paths, detours)
    ga = run_within(context, model, context.box, seeds, on_generation, snapshots)
    if is_memetic and coarse is None and not ga.feasible \
            and ga.stop_reason not in ('time', 'cancelled'):
        # A restart: the GA found nothing from the detours; the coarse grid's path may lead.
        coarse = coarse_grid(context, model, q_start, q_target)
        if coarse is not None:
            seeds = [model.values_along(coarse.path)] + seeds
            ga = run_within(context, model, context.box, seeds, on_generation)
    found = (free if is_memetic else straight(problem, q_start, q_target)) or cheaper(
        from_ga(model, ga, 'ga', context.box, config), fewer)
    if coarse is not None and (found is None or (
            found.source == 'ga' and found.cost > GRID_PREFERENCE * coarse.cost)):
        found = prefer(found, from_grid(problem, coarse, context.should_stop))
    return found, ga, model


def coarse_grid(context: Context, model: PathModel, q_start: FloatArray,
                q_target: FloatArray) -> cspace.GridPath | None:
    """Search the coarse certified grid (:data:`COARSE_NODES`); None when it finds no path."""
    problem = context.problem
    relevant = len(problem.scene.relevant_to(problem.arm.outer_radius).obstacles)
    if not (COARSE_NODES and problem.interior_points and relevant <= MANY_OBSTACLES):
        return None
    coarse = cspace.search(problem.arm, problem.scene, joint_weights(problem.mu),
                           q_start[None], q_target[None],
                           cspace.resolution_for(problem.arm.joint_limits, COARSE_NODES),
                           problem.execution_margin, should_stop=context.should_stop,
                           second_look=model.rounds_ends)
    return coarse if coarse is not None and coarse.found else None


def follow(context: Context, q_start: FloatArray, found: cspace.GridPath) -> Candidate | None:
    """Seed the GA with a certified grid path; report the grid path when it cannot follow."""
    problem = context.problem
    model = PathModel(problem, q_start, context.config.path_space, found.path[-1])
    grid = from_grid(problem, found, context.should_stop)
    smooth = None
    if problem.interior_points and time.perf_counter() < context.deadline:
        seeds = [model.values_along(found.path if grid is None else grid.q)]
        smooth = from_ga(model, run_within(context, model, context.box, seeds), 'seeded_ga',
                         context.box, context.config)
    return prefer(smooth, grid)


def run_within(context: Context, model: PathModel, box: tuple[FloatArray, FloatArray],
               seeds: list[FloatArray], on_generation: Progress | None = None,
               snapshots: Collection[int] = (), generations: int | None = None) -> GAResult:
    """
    Run the GA within what is left of the budget: one generation at least.

    :param generations: at most this many generations (default: the configuration's).
    """
    left = max(context.deadline - time.perf_counter(), 1e-9)
    config = context.config.with_overrides(max_planning_time=left)
    if generations is not None:
        config = config.with_overrides(generations=min(generations, config.generations))
    return run_ga(model.evaluate, *box, config,
                  should_stop=context.should_stop, on_generation=on_generation,
                  snapshot_generations=snapshots, seeds=seeds, kernel=model.kernel_spec())


def from_ga(model: PathModel, ga: GAResult, source: str,
            box: tuple[FloatArray, FloatArray] | None = None,
            config: GAConfig | None = None) -> Candidate | None:
    """
    Polish the GA's best in its box; take the best candidate whose dense path passes.

    Memetic (``config.memetic``): the best few feasible candidates by
    :func:`trajga_ros.planning.memetic.polish_best`; otherwise the best by the compass search.
    """
    feasible = ga.candidate_violations == 0
    candidates, costs = ga.candidates[feasible], ga.candidate_costs[feasible]
    if REFINE and len(candidates) and candidates.shape[1] \
            and len(model.scene.obstacles) <= MANY_OBSTACLES:
        if config is not None and config.memetic:
            candidates = np.concatenate([memetic.polish_best(model, candidates, costs, box,
                                                             config.seed), candidates])
        else:
            polished, cost = refine(model, candidates[0], float(costs[0]), box)
            if cost < costs[0]:
                candidates = np.concatenate([polished[None, :], candidates])
    chosen = first_dense_feasible(model, candidates)
    if chosen is None:
        return None
    values, xy, q = chosen
    return Candidate(q, xy, float(joint_motion_cost_axis_first(q.T, model.weights)), source,
                     values, ga, model.interior_points(values))


def straight(problem: PlanningProblem, q_start: FloatArray, q_target: FloatArray,
             model: PathModel | None = None) -> Candidate | None:
    """
    Return the straight joint motion when it is collision-free.

    :param model: a path model of the problem: its :meth:`PathModel.certified` (compiled when
        it can be) makes the check; default :func:`joint_paths.straight_motion`'s.
    """
    if model is None:
        q = joint_paths.straight_motion(problem, q_start, q_target)
    else:
        q = joint_paths.densify(np.stack([q_start, q_target]))
        free = np.all(problem.arm.within_limits(q)) and np.all(model.certified(
            q.T[:, None, :], problem.execution_margin, joint_paths.SUBDIVISIONS))
        q = q if free else None
    if q is None:
        return None
    return Candidate(q, problem.arm.forward(q), joint_paths.cost(problem, q),
                     'straight_joint_motion')


def from_grid(problem: PlanningProblem, found: cspace.GridPath,
              should_stop: Callable[[], bool] | None) -> Candidate | None:
    """
    Make a certified grid path reportable: a grid four times as fine is searched first.

    :return: the cheaper of the two, shortened and densified (None if neither passes).
    """
    paths = [found]
    nodes = 4 * found.nodes
    if nodes <= FINER_GRID_NODES:
        finer = cspace.search(problem.arm, problem.scene, joint_weights(problem.mu),
                              found.path[:1], found.path[-1:],
                              cspace.resolution_for(problem.arm.joint_limits, nodes),
                              problem.execution_margin, should_stop=should_stop)
        if finer is not None and finer.found and finer.cost < found.cost:
            paths.insert(0, finer)
    for path in paths:
        polyline = joint_paths.report_polyline(problem, path.path)
        if polyline is not None:
            return Candidate(polyline, problem.arm.forward(polyline),
                             joint_paths.cost(problem, polyline), 'joint_space_grid')
    return None


def cheaper(path: Candidate | None, other: Candidate | None) -> Candidate | None:
    """Return the cheaper of two candidates (either may be None)."""
    if path is None or (other is not None and other.cost < path.cost):
        return other
    return path


def prefer(smooth: Candidate | None, grid: Candidate | None) -> Candidate | None:
    """Take the smooth path unless the grid's is more than GRID_PREFERENCE times cheaper."""
    if smooth is None or (grid is not None and smooth.cost > GRID_PREFERENCE * grid.cost):
        return grid
    return smooth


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
        if not valid.all():
            continue
        if model.certified(q, problem.execution_margin, subdivisions(q.shape[-1] - 1)).all():
            return values, xy[:, 0].T.copy(), q[:, 0].T.copy()
    return None
