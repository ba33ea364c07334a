"""
A binary-coded genetic algorithm, after Tian & Collins (2004), Fig. 4 and 5.

The engine knows nothing of arms or paths: it minimises a vectorised cost over real parameters
bounded by ``[lower, upper]``, each coded as an ``L``-bit gene (eq. 5,
:mod:`trajga_ros.ga.coding`). Every candidate also carries a constraint violation (0 for a
feasible one): feasible candidates always rank ahead of infeasible ones, feasible ones by cost,
infeasible ones by violation, then cost. A generation is reproduction, crossover and mutation
(:mod:`trajga_ros.ga.operators`), with optional elitism; each distinct chromosome is scored once
(:mod:`trajga_ros.ga.cache`). All randomness comes from the one ``numpy.random.Generator``
given, so equal seeds give identical runs.

:func:`run_ga` runs the same algorithm compiled (:mod:`trajga_ros.ga.compiled`, the whole
generation loop in :mod:`trajga_ros.fast`) when the caller hands it the kernels' description of
the cost (``kernel=``, a :class:`~trajga_ros.planning.model.PathModel`'s ``kernel_spec()``);
:func:`run_ga_reference`, the numpy engine, is the reference it is tested against. Each is
deterministic for a seed; they draw different random streams.
"""

from __future__ import annotations

import math
import time
from typing import Callable, Collection, TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.ga import operators
from trajga_ros.ga.cache import EvaluationCache, Evaluator
from trajga_ros.ga.coding import decode, initial_population
from trajga_ros.ga.config import GAConfig
from trajga_ros.ga.result import GAResult, STAGNATION_TOLERANCE

if TYPE_CHECKING:
    from trajga_ros.fast.interface import ScoreSpec

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BitArray = NDArray[np.uint8]

# The first Generator of a process costs about 10 ms (lazy initialisation inside numpy); pay
# it at import rather than inside the first plan's time budget.
np.random.default_rng(0)

__all__ = ['Evaluator', 'GAResult', 'run_ga', 'run_ga_reference', 'STAGNATION_TOLERANCE']


class _HallOfFame:
    """The best distinct individuals seen so far, kept as packed chromosomes."""

    def __init__(self, size: int) -> None:
        self.size = size
        self.entries: dict[bytes, tuple[float, float, BitArray]] = {}

    def offer(self, population: BitArray, cost: FloatArray, violation: FloatArray,
              order: IntArray) -> None:
        for i in order[:self.size]:
            key = population[i].tobytes()
            if key not in self.entries:
                self.entries[key] = (float(violation[i]), float(cost[i]), population[i].copy())
        if len(self.entries) > self.size:
            kept = sorted(self.entries.items(), key=lambda item: item[1][:2])[:self.size]
            self.entries = dict(kept)

    def ranked(self) -> list[tuple[float, float, BitArray]]:
        return sorted(self.entries.values(), key=lambda entry: entry[:2])

    def best(self) -> BitArray:
        return min(self.entries.values(), key=lambda entry: entry[:2])[2]


def run_ga(evaluate: Evaluator, lower: ArrayLike, upper: ArrayLike, config: GAConfig,
           rng: np.random.Generator | None = None, *,
           should_stop: Callable[[], bool] | None = None,
           on_generation: Callable[[int, float, bool, float], None] | None = None,
           hall_of_fame: int = 8, snapshot_generations: Collection[int] = (),
           seeds: ArrayLike | None = None, kernel: ScoreSpec | None = None) -> GAResult:
    """
    Minimise ``evaluate`` over the box ``[lower, upper]`` with a binary-coded GA (Fig. 5).

    :param evaluate: vectorised cost and violation of decoded parameters.
    :param lower: ``Min`` of every gene, shape ``(genes,)``; ``genes`` may be 0.
    :param upper: ``Max`` of every gene, shape ``(genes,)``.
    :param config: the GA settings.
    :param rng: the random generator (default: seeded from ``config.seed``).
    :param should_stop: polled once per generation; True cancels the run (cooperative).
    :param on_generation: called after every generation with ``(generation, best cost,
        best is feasible, elapsed seconds)``.
    :param hall_of_fame: how many distinct best individuals to return as candidates.
    :param snapshot_generations: generations after which to record the best individual so far
        (``GAResult.snapshots``), e.g. ``(5, 100, 500)`` for the paper's Fig. 9.
    :param seeds: parameters, shape ``(s, genes)``, coded to the nearest chromosomes
        (:func:`~trajga_ros.ga.coding.encode`) in place of the first ``s`` random individuals
        of the initial population (at most the whole of it): good guesses to start from.
    :param kernel: the compiled kernels' description of the same cost
        (:meth:`trajga_ros.planning.model.PathModel.kernel_spec`): given, the whole generation
        loop runs compiled and scores candidates by it, not by ``evaluate`` (the callbacks are
        then called every few generations, for each generation, and the clock is read as
        often); None (default): :func:`run_ga_reference`. The caller decides, once.
    :return: the best individual ever seen and the run's history.
    """
    if kernel is not None and np.size(lower) > 0:
        # Imported here: the compiled loop imports numba, the reference must not need it.
        from trajga_ros.ga import compiled
        return compiled.run_ga_compiled(
            kernel, lower, upper, config, rng, should_stop=should_stop,
            on_generation=on_generation, hall_of_fame=hall_of_fame,
            snapshot_generations=snapshot_generations, seeds=seeds)
    return run_ga_reference(evaluate, lower, upper, config, rng, should_stop=should_stop,
                            on_generation=on_generation, hall_of_fame=hall_of_fame,
                            snapshot_generations=snapshot_generations, seeds=seeds)


def run_ga_reference(evaluate: Evaluator, lower: ArrayLike, upper: ArrayLike,
                     config: GAConfig, rng: np.random.Generator | None = None, *,
                     should_stop: Callable[[], bool] | None = None,
                     on_generation: Callable[[int, float, bool, float], None] | None = None,
                     hall_of_fame: int = 8, snapshot_generations: Collection[int] = (),
                     seeds: ArrayLike | None = None) -> GAResult:
    """:func:`run_ga` in numpy, a generation at a time: the reference (the same arguments)."""
    started = time.perf_counter()
    rng = rng if rng is not None else np.random.default_rng(config.seed)
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    length = lower.size * config.bits
    population = initial_population(rng, config, lower, upper, seeds)
    n = len(population)
    weights = operators.rank_weights(n, config.selection_pressure)
    fame = _HallOfFame(hall_of_fame)
    result = GAResult(best=np.zeros(lower.size), candidates=np.zeros((0, lower.size)))
    best_key = (math.inf, math.inf)
    last_improvement = 0

    def decode_population(bits: BitArray) -> FloatArray:
        return decode(bits, config.bits, lower, upper, config.gray_code)

    evaluate_population = EvaluationCache(evaluate, decode_population)

    for generation in range(1, config.generations + 1):
        cost, violation = evaluate_population(population)
        result.evaluations += len(population)
        result.unique_evaluations = evaluate_population.unique
        order = operators.rank_order(cost, violation)
        fame.offer(population, cost, violation, order)
        best = order[0]
        key = (float(violation[best]), float(cost[best]))
        if key < best_key:
            improved = best_key[0] > 0 or key[1] < best_key[1] * (1.0 - STAGNATION_TOLERANCE)
            best_key = key
            if improved:
                last_improvement = generation
        feasible = violation == 0
        result.best_history.append(best_key[1] if best_key[0] == 0 else math.inf)
        result.mean_history.append(float(np.mean(cost[feasible])) if feasible.any()
                                   else math.nan)
        result.feasible_history.append(float(np.mean(feasible)))
        result.generations = generation
        if generation in snapshot_generations:
            result.snapshots[generation] = decode_population(fame.best()[None, :])[0]
        elapsed = time.perf_counter() - started
        if on_generation is not None:
            on_generation(generation, result.best_history[-1], best_key[0] == 0, elapsed)
        if length == 0:
            break
        if generation == config.generations:
            result.stop_reason = 'generations'
            break
        if should_stop is not None and should_stop():
            result.stop_reason = 'cancelled'
            break
        if elapsed >= config.max_planning_time:
            result.stop_reason = 'time'
            break
        if (config.stagnation_generations and best_key[0] == 0
                and generation - last_improvement >= config.stagnation_generations):
            result.stop_reason = 'stagnation'
            break
        population = _next_generation(rng, population, order, weights, config)

    ranked = fame.ranked()
    bits = np.array([entry[2] for entry in ranked], dtype=np.uint8).reshape(len(ranked), length)
    result.candidates = decode_population(bits)
    result.candidate_violations = np.array([entry[0] for entry in ranked])
    result.candidate_costs = np.array([entry[1] for entry in ranked])
    result.best = result.candidates[0]
    result.best_violation, result.best_cost = ranked[0][0], ranked[0][1]
    result.elapsed = time.perf_counter() - started
    return result


def _next_generation(rng: np.random.Generator, population: BitArray, order: IntArray,
                     weights: FloatArray, config: GAConfig) -> BitArray:
    """Reproduction, crossover and mutation (Fig. 4), with optional elitism."""
    n = len(population)
    if config.selection == 'roulette':
        parents = order[operators.roulette_select(rng, weights, n)]
    else:
        rank = np.empty(n, dtype=np.int64)
        rank[order] = np.arange(n)
        parents = operators.tournament_select(rng, rank, n, config.tournament_size)
    crossover = operators.single_point_crossover if config.crossover == 'single_point' \
        else operators.uniform_crossover
    children = crossover(rng, population[parents], config.crossover_rate)
    children = operators.bit_flip_mutation(rng, children, config.mutation_rate)
    if config.elitism:
        children[:config.elitism] = population[order[:config.elitism]]
    return children
