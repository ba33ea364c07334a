"""
The planners trajga is compared with, behind one interface: ``run(task, seed) -> [Attempt]``.

- trajga itself (:func:`trajga_ros.planning.planner.plan`, presets ``paper`` and ``default``);
- OMPL (PyPI ``ompl``) in the 2-D joint space: RRTConnect with OMPL's path simplification (what
  MoveIt runs by default), and RRT* (asymptotically optimal) read at several time budgets of
  one anytime run; the objective is our weighted-L1 ``T`` (a custom OptimizationObjective);
- scipy's ``differential_evolution`` and CMA-ES (``cma``) over trajga's interior-point
  parameterisation, scored by the same :class:`trajga_ros.planning.planner.PathModel`;
- a plain GA written with DEAP, one individual at a time, at the ``paper`` preset's settings.

Every planner sees the same collision model (:mod:`benchmarks.model`); the caller computes the
cost, the verdict of the independent checker and the execution time of what it claims.
"""

from __future__ import annotations

import atexit
import bisect
from dataclasses import dataclass, field
import math
import os
import random
import sys
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.collision import interval_safety
from trajga_ros.ga import decode, PRESETS, rank_weights
from trajga_ros.planning import first_dense_feasible, PathModel, plan

from benchmarks.model import MAX_PIECE, Task

FloatArray = NDArray[np.float64]

#: Added per constraint violation to the cost seen by the scalar optimisers: larger than any
#: cost, so that every feasible candidate beats every infeasible one, and infeasible ones are
#: ordered by violation, then cost, as the GA's ranking does (:func:`genetic.rank_order`).
PENALTY = 1e4
#: Cost (rad) standing for a path with unreachable samples (NaN cost).
_NAN_COST = 1e3


@dataclass
class Attempt:
    """
    What one planner returned for one scene and seed (at one time budget).

    :ivar planner: the planner's label in the report.
    :ivar claimed: True when the planner says it found a valid path.
    :ivar q_path: that path (rad), shape ``(n, 2)``; None when none is claimed.
    :ivar plan_time_s: wall time (s) of the search and the planner's own final checks.
    :ivar smooth: True when the path is a dense sampling of a smooth curve (time-parameterised
        by TOPP-RA along a spline), False for a polyline with corners (stops at each corner).
    :ivar duration_s: execution time when the planner computed it itself (trajga), else None.
    :ivar note: outcome or remark.
    :ivar extra: planner-specific counters (evaluations, generations...).
    """

    planner: str
    claimed: bool
    q_path: FloatArray | None
    plan_time_s: float
    smooth: bool
    duration_s: float | None = None
    note: str = ''
    extra: dict[str, Any] = field(default_factory=dict)


# --- trajga ------------------------------------------------------------------------------------

def run_trajga(task: Task, seed: int, preset: str) -> list[Attempt]:
    """Plan with :func:`trajga_ros.planning.planner.plan` and a preset (overrides on top)."""
    config = PRESETS[preset].with_overrides(**task.ga_overrides, seed=seed)
    result = plan(task.problem, config)
    return [Attempt(
        f'trajga {preset}', result.feasible, result.joint_path if result.feasible else None,
        result.plan_time_s, True,
        result.trajectory.duration if result.trajectory is not None else None,
        result.outcome.value,
        {'generations': result.generations, 'evaluations': result.evaluations,
         'unique_evaluations': result.unique_evaluations})]


# --- OMPL --------------------------------------------------------------------------------------

def ompl_available() -> bool:
    """Tell whether the ``ompl`` package imports."""
    try:
        import ompl.base  # noqa: F401
    except ImportError:
        return False
    return True


_OMPL_READY = False


def _ompl() -> tuple[Any, Any, Any]:
    """Import OMPL once, quiet, with a fixed seed of its random stream."""
    global _OMPL_READY
    from ompl import base as ob
    from ompl import geometric as og
    from ompl import util as ou
    if not _OMPL_READY:
        ou.setLogLevel(ou.LOG_ERROR)
        # nanobind reports the Python subclasses that OMPL's C++ side still holds (validator,
        # objective) as leaks when the interpreter exits: noise after the work is done. Close
        # stderr just before that report, after every other exit handler has run.
        atexit.register(_silence_stderr)
        # OMPL seeds every sampler from one process-wide stream that can be seeded only before
        # its first use: runs are reproducible as a sequence, not one by one.
        ou.RNG.setSeed(2004)
        _OMPL_READY = True
    return ob, og, ou


def _silence_stderr() -> None:
    sys.stderr.flush()
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 2)


def _state_to_array(state: Any) -> FloatArray:
    return np.array([state[0], state[1]])


def _make_setup(task: Task) -> tuple[Any, Any, list[Any]]:
    """
    Build an OMPL SimpleSetup on our model: joint-limit bounds, validity, motion, objective.

    :return: ``(setup, objective, objects to keep alive)``.
    """
    ob, og, _ = _ompl()
    problem = task.problem
    lengths, scene = problem.arm.link_lengths, problem.scene
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    for j, (lower, upper) in enumerate(problem.arm.joint_limits):
        bounds.setLow(j, float(lower))
        bounds.setHigh(j, float(upper))
    space.setBounds(bounds)
    setup = og.SimpleSetup(space)
    info = setup.getSpaceInformation()

    def state_valid(state: Any) -> bool:
        q = _state_to_array(state)
        if not problem.arm.within_limits(q):
            return False
        # A motion of length 0: the configuration itself, with the certificate's geometry.
        return bool(interval_safety(np.stack([q, q]), lengths, scene, 0.0)[0])

    class MotionValidator(ob.MotionValidator):
        """Straight joint motion, certified piece by piece (pieces of at most 1 deg)."""

        def __init__(self, si: Any) -> None:
            super().__init__(si)

        def checkMotion(self, s1: Any, s2: Any, *last_valid: Any) -> bool:  # noqa: N802
            # polyline_is_safe for one segment, inlined: this is OMPL's hot path. The states
            # come from the bounded space, so they are inside the joint limits.
            a = np.array([s1[0], s1[1]])
            step = np.array([s2[0], s2[1]]) - a
            pieces = max(1, math.ceil(float(np.max(np.abs(step))) / MAX_PIECE))
            q = a + np.linspace(0.0, 1.0, pieces + 1)[:, None] * step
            return bool(np.all(interval_safety(q, lengths, scene, 0.0)))

    class WeightedL1Objective(ob.OptimizationObjective):
        """``T`` of a motion: ``mu |dq1| + (1 - mu) |dq2|`` (eq. 6, 7); no state cost."""

        def __init__(self, si: Any) -> None:
            super().__init__(si)
            self.weights = task.weights

        def stateCost(self, state: Any) -> Any:  # noqa: N802
            return ob.Cost(0.0)

        def motionCost(self, s1: Any, s2: Any) -> Any:  # noqa: N802
            return ob.Cost(float(self.weights[0] * abs(s1[0] - s2[0])
                                 + self.weights[1] * abs(s1[1] - s2[1])))

    setup.setStateValidityChecker(state_valid)
    validator = MotionValidator(info)
    info.setMotionValidator(validator)
    objective = WeightedL1Objective(info)
    setup.setOptimizationObjective(objective)
    start, goal = space.allocState(), space.allocState()
    for state, q in ((start, task.q_start), (goal, task.q_goal)):
        state[0], state[1] = float(q[0]), float(q[1])
    setup.setStartAndGoalStates(start, goal)
    return setup, objective, [space, bounds, info, validator, objective, start, goal, state_valid]


def _solution(setup: Any) -> FloatArray:
    path = setup.getSolutionPath()
    return np.array([[path.getState(i)[0], path.getState(i)[1]]
                     for i in range(path.getStateCount())])


def run_rrt_connect(task: Task, seed: int, timeout: float = 1.0) -> list[Attempt]:
    """
    RRTConnect, then OMPL's path simplification (MoveIt's default pipeline).

    :param timeout: planning time limit (s); simplification runs after it, until it converges.
    """
    _, og, _ = _ompl()
    started = time.perf_counter()
    setup, _, keep = _make_setup(task)
    setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
    status = setup.solve(timeout)
    exact = bool(setup.haveExactSolutionPath())
    if exact:
        setup.simplifySolution()
    q = _solution(setup) if exact else None
    elapsed = time.perf_counter() - started
    del keep
    return [Attempt('OMPL RRTConnect+simplify', exact, q, elapsed, False,
                    note=str(status.asString()) if hasattr(status, 'asString') else str(status))]


def run_rrt_star(task: Task, seed: int, budgets: tuple[float, ...] = (0.1, 0.3, 1.0)
                 ) -> list[Attempt]:
    """
    RRT* with the ``T`` objective, read at every budget of one anytime run.

    Calling ``solve`` again continues the same tree, so the result at budget ``b`` is what a run
    with a time limit of ``b`` s would return (plus the bookkeeping of the earlier reads).
    """
    _, og, _ = _ompl()
    started = time.perf_counter()
    setup, _, keep = _make_setup(task)
    setup.setPlanner(og.RRTstar(setup.getSpaceInformation()))
    attempts, spent = [], 0.0
    for budget in budgets:
        setup.solve(max(1e-3, budget - spent))
        exact = bool(setup.haveExactSolutionPath())
        q = _solution(setup) if exact else None
        spent = time.perf_counter() - started
        attempts.append(Attempt(f'OMPL RRT* {budget:g} s', exact, q, spent, False,
                                note='exact' if exact else 'no exact solution',
                                extra={'budget_s': budget}))
    del keep
    return attempts


# --- optimisers over trajga's parameterisation -----------------------------------------------

def _search_box(task: Task) -> tuple[FloatArray, FloatArray]:
    """Bounds of the interior-point coordinates: the GA's (eq. 5's Min and Max)."""
    problem = task.problem
    bounds = problem.search_bounds if problem.search_bounds is not None \
        else problem.arm.workspace_bounds()
    k = problem.interior_points
    return np.tile(bounds[:, 0], k), np.tile(bounds[:, 1], k)


def penalised(cost: FloatArray, violation: FloatArray) -> FloatArray:
    """Scalar fitness with the GA's order: feasible by cost, then by violation and cost."""
    cost = np.where(np.isfinite(cost), cost, _NAN_COST)
    return cost + PENALTY * violation


def dense_feasible(model: PathModel, candidates: FloatArray) -> FloatArray | None:
    """
    Return the joint path of the first candidate that passes the planner's final check.

    :func:`trajga_ros.planning.planner.first_dense_feasible`, what
    :func:`trajga_ros.planning.planner.plan` does after the GA, so every optimiser's path is
    held to the same standard.
    """
    chosen = first_dense_feasible(model, candidates)
    return None if chosen is None else chosen[2]


def _finish_optimiser(label: str, model: PathModel, values: FloatArray, fitness: FloatArray,
                      started: float, extra: dict[str, Any]) -> list[Attempt]:
    """Keep the feasible candidates, best first, and report the first dense-feasible one."""
    order = np.argsort(fitness)
    feasible = order[fitness[order] < PENALTY]
    q = dense_feasible(model, values[feasible[:8]])
    elapsed = time.perf_counter() - started
    note = 'feasible' if q is not None else ('no feasible candidate' if len(feasible) == 0
                                             else 'no candidate passed the dense check')
    return [Attempt(label, q is not None, q, elapsed, True, note=note, extra=extra)]


def run_differential_evolution(task: Task, seed: int, path_space: str = 'polar',
                               max_time: float = 5.0) -> list[Attempt]:
    """
    Run scipy's DE (best1bin, population 15 x dimensions, tol 0.01), whole populations a call.

    :param path_space: the Hermite curve's coordinates, as the ``default`` preset's (polar).
    :param max_time: wall-time budget (s), like the ``default`` preset's.
    """
    from scipy.optimize import differential_evolution

    started = time.perf_counter()
    model = PathModel(task.problem, task.q_start, path_space)
    lower, upper = _search_box(task)
    evaluations = [0]

    def fitness(x: FloatArray) -> FloatArray:
        # vectorized=True hands over the population as columns: shape (dimensions, size).
        evaluations[0] += x.shape[1]
        return penalised(*model.evaluate(x.T))

    def out_of_time(intermediate_result: Any) -> None:
        # scipy passes an OptimizeResult to a callback whose parameter has this name.
        if time.perf_counter() - started > max_time:
            raise StopIteration

    result = differential_evolution(fitness, list(zip(lower, upper)), maxiter=300, popsize=15,
                                    tol=0.01, polish=False, vectorized=True,
                                    updating='deferred', rng=np.random.default_rng(seed),
                                    callback=out_of_time)
    return _finish_optimiser('DE (scipy)', model, result.population,
                             result.population_energies, started,
                             {'evaluations': evaluations[0], 'generations': int(result.nit)})


def cma_available() -> bool:
    """Tell whether the ``cma`` package imports."""
    try:
        import cma  # noqa: F401
    except ImportError:
        return False
    return True


def run_cma_es(task: Task, seed: int, path_space: str = 'polar', max_time: float = 5.0,
               max_evaluations: int = 4000, population: int = 24) -> list[Attempt]:
    """
    CMA-ES (``cma``) in the unit box of the interior points, a whole population per call.

    The start is a uniform random point (from ``seed``) with step size 0.3 of the box; the
    default population (8 or 9 here) gets stuck on the penalty's plateaus, 24 does not.
    """
    import cma

    started = time.perf_counter()
    model = PathModel(task.problem, task.q_start, path_space)
    lower, upper = _search_box(task)
    rng = np.random.default_rng(seed)
    strategy = cma.CMAEvolutionStrategy(
        rng.uniform(0.0, 1.0, lower.size), 0.3,
        {'bounds': [0.0, 1.0], 'seed': seed + 1, 'verbose': -9, 'popsize': population,
         'maxfevals': max_evaluations, 'timeout': max_time, 'tolfun': 1e-6})
    best_values, best_fitness = [], []
    evaluations = 0
    while not strategy.stop():
        unit = np.array(strategy.ask())
        values = lower + unit * (upper - lower)
        scores = penalised(*model.evaluate(values))
        strategy.tell(list(unit), scores.tolist())
        evaluations += len(unit)
        keep = np.argsort(scores)[:2]
        best_values.extend(values[keep])
        best_fitness.extend(scores[keep])
    return _finish_optimiser('CMA-ES (cma)', model, np.array(best_values),
                             np.array(best_fitness), started,
                             {'evaluations': evaluations, 'generations': strategy.countiter})


# --- a plain GA, one individual at a time (DEAP) ---------------------------------------------

def deap_available() -> bool:
    """Tell whether the ``deap`` package imports."""
    try:
        import deap  # noqa: F401
    except ImportError:
        return False
    return True


_DEAP_TYPES: dict[str, Any] = {}


def run_deap_ga(task: Task, seed: int, generations: int | None = None) -> list[Attempt]:
    """
    Run the paper's GA as one would write it with DEAP: every individual scored on its own.

    Settings of the ``paper`` preset: population 120, 12-bit plain binary genes, roulette
    reproduction over the same rank weights (``exp(-4 i / (n - 1))``,
    :func:`trajga_ros.ga.engine.rank_weights`), single-point crossover with probability 0.3,
    per-bit mutation 0.005, 500 generations, no elitism, the best individual ever seen
    returned, the Cartesian Hermite path, the same 60 s cap; the same dense final check.
    DEAP re-scores only individuals that crossover or mutation changed.
    """
    from deap import base, creator, tools

    config = PRESETS['paper'].with_overrides(**task.ga_overrides, seed=seed)
    generations = config.generations if generations is None else generations
    if not _DEAP_TYPES:
        # Fitness (violation, cost), both minimised; DEAP compares the tuples in order, which
        # is the GA's ranking: feasible first, by cost; then by violation.
        creator.create('TrajgaFitness', base.Fitness, weights=(-1.0, -1.0))
        creator.create('TrajgaIndividual', list, fitness=creator.TrajgaFitness)
        _DEAP_TYPES['individual'] = creator.TrajgaIndividual
    individual_type = _DEAP_TYPES['individual']

    started = time.perf_counter()
    random.seed(seed)
    model = PathModel(task.problem, task.q_start, config.path_space)
    lower, upper = _search_box(task)
    length = lower.size * config.bits
    weights = rank_weights(config.population_size, config.selection_pressure).tolist()
    cumulative = list(np.cumsum(weights))

    def evaluate(individual: list[int]) -> tuple[float, float]:
        values = decode(np.array(individual, dtype=np.uint8)[None], config.bits, lower, upper)
        cost, violation = model.evaluate(values)
        cost_value = float(cost[0])
        return float(violation[0]), cost_value if math.isfinite(cost_value) else _NAN_COST

    def select_rank_roulette(population: list[Any], count: int) -> list[Any]:
        ranked = sorted(population, key=lambda ind: ind.fitness, reverse=True)
        return [ranked[min(bisect.bisect_right(cumulative, random.random() * cumulative[-1]),
                           len(ranked) - 1)] for _ in range(count)]

    toolbox = base.Toolbox()
    toolbox.register('bit', random.randint, 0, 1)
    toolbox.register('individual', tools.initRepeat, individual_type, toolbox.bit, length)
    toolbox.register('population', tools.initRepeat, list, toolbox.individual)
    toolbox.register('evaluate', evaluate)
    toolbox.register('mate', tools.cxOnePoint)
    toolbox.register('mutate', tools.mutFlipBit, indpb=config.mutation_rate)
    toolbox.register('select', select_rank_roulette)

    population = toolbox.population(n=config.population_size)
    fame = tools.HallOfFame(8)
    evaluations = 0
    done = 0
    for generation in range(generations):
        fresh = [ind for ind in population if not ind.fitness.valid]
        for ind in fresh:
            ind.fitness.values = toolbox.evaluate(ind)
        evaluations += len(fresh)
        fame.update(population)
        done = generation + 1
        if done == generations or time.perf_counter() - started >= config.max_planning_time:
            break
        offspring = [toolbox.clone(ind) for ind in toolbox.select(population, len(population))]
        for first, second in zip(offspring[::2], offspring[1::2]):
            if random.random() < config.crossover_rate:
                toolbox.mate(first, second)
                del first.fitness.values, second.fitness.values
        for ind in offspring:
            before = list(ind)
            toolbox.mutate(ind)
            if ind != before and ind.fitness.valid:
                del ind.fitness.values
        population = offspring

    feasible = [ind for ind in fame if ind.fitness.values[0] == 0]
    q = dense_feasible(model, decode(np.array(feasible, dtype=np.uint8), config.bits, lower,
                                     upper)) if feasible else None
    elapsed = time.perf_counter() - started
    note = 'feasible' if q is not None else 'no feasible candidate'
    return [Attempt('plain GA (DEAP)', q is not None, q, elapsed, True, note=note,
                    extra={'evaluations': evaluations, 'generations': done})]
