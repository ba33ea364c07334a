"""
A plain GA written with DEAP, one individual at a time, at the ``paper`` preset's settings.

What one would write without a vectorised evaluator: the yardstick of the speed-up of trajga's
own GA (the same coding, selection weights, operators and final check).
"""

from __future__ import annotations

import bisect
import math
import random
import time
from typing import Any

import numpy as np
from trajga_ros.ga import decode, PRESETS, rank_weights
from trajga_ros.planning import PathModel

from benchmarks.model import Task
from benchmarks.peers.common import Attempt, dense_feasible, NAN_COST, search_box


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
    :func:`trajga_ros.ga.rank_weights`), single-point crossover with probability 0.3,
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
    lower, upper = search_box(task)
    length = lower.size * config.bits
    weights = rank_weights(config.population_size, config.selection_pressure).tolist()
    cumulative = list(np.cumsum(weights))

    def evaluate(individual: list[int]) -> tuple[float, float]:
        values = decode(np.array(individual, dtype=np.uint8)[None], config.bits, lower, upper)
        cost, violation = model.evaluate(values)
        cost_value = float(cost[0])
        return float(violation[0]), cost_value if math.isfinite(cost_value) else NAN_COST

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
