"""
A binary-coded genetic algorithm, after Tian & Collins (2004), Fig. 4 and 5.

The engine knows nothing of arms or paths: it minimises a vectorised cost over real parameters
bounded by ``[lower, upper]``, each coded as an ``L``-bit gene (eq. 5). Every candidate also
carries a constraint violation (0 for a feasible one): feasible candidates always rank ahead of
infeasible ones, feasible ones by cost, infeasible ones by violation, then cost.

Reproduction is a roulette wheel over exponential rank weights, ``w_i = exp(-s i / (n - 1))``
for the candidate of rank ``i`` (0 = best): the paper does not say how a cost becomes a slot
width; ranks make the wheel independent of the scale of the cost and of the penalty given to
infeasible paths, and with ``s = selection_pressure = 4`` the best slot is ``e^4 = 55`` times the
worst (linear ranking cannot exceed 2 times the average, which proved too weak for the paper's
settings: see the README's benchmark). Crossover is single-point, mutation
flips each bit independently. All randomness comes from the one ``numpy.random.Generator``
given, so equal seeds give identical runs.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields, replace
import math
import time
from typing import Callable, Collection

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BitArray = NDArray[np.uint8]

#: An improvement of the best cost smaller than this fraction does not reset the stagnation
#: count: the GA would otherwise polish the last digits for many generations.
STAGNATION_TOLERANCE = 1e-3

# The first Generator of a process costs about 10 ms (lazy initialisation inside numpy); pay
# it at import rather than inside the first plan's time budget.
np.random.default_rng(0)

#: ``evaluate(values) -> (cost, violation)``: values ``(n, genes)``, both outputs ``(n,)``.
Evaluator = Callable[[FloatArray], tuple[FloatArray, FloatArray]]


@dataclass(frozen=True)
class GAConfig:
    """
    Settings of the genetic algorithm; see :data:`PRESETS` for the named sets.

    :param population_size: individuals per generation (>= 2).
    :param bits: bits per gene ``L`` (1..30).
    :param crossover_rate: probability that a pair of parents is crossed (0..1).
    :param mutation_rate: probability that a bit is flipped (0..1).
    :param generations: evaluated generations, the initial one included (>= 1).
    :param selection: ``'roulette'`` (rank-weighted wheel) or ``'tournament'``.
    :param selection_pressure: for the roulette, ``s`` in the slot widths ``exp(-s i/(n-1))``
        (0..20; 0 gives every rank the same chance).
    :param tournament_size: for the tournament, candidates drawn per selection (>= 2).
    :param crossover: ``'single_point'`` (the paper) or ``'uniform'`` (a mask of fair coins).
    :param elitism: best individuals copied unchanged into the next generation (>= 0).
    :param gray_code: read genes as Gray code, so that neighbouring values differ by one bit.
    :param stagnation_generations: stop when the best feasible cost has not improved by more
        than :data:`STAGNATION_TOLERANCE` for this many generations (0: never).
    :param max_planning_time: wall-time budget (s) for the whole run, checked every generation.
    :param seed: seed of the random generator (None: fresh entropy).
    :param path_space: read by the planner, not by this engine: the coordinates in which a
        candidate's points are joined by the Hermite cubic, ``'cartesian'`` (the paper) or
        ``'polar'`` (see :func:`trajga_ros.core.hermite.sample_path`).
    """

    population_size: int = 120
    bits: int = 12
    crossover_rate: float = 0.3
    mutation_rate: float = 0.005
    generations: int = 500
    selection: str = 'roulette'
    selection_pressure: float = 4.0
    tournament_size: int = 2
    crossover: str = 'single_point'
    elitism: int = 0
    gray_code: bool = False
    stagnation_generations: int = 0
    max_planning_time: float = math.inf
    seed: int | None = None
    path_space: str = 'cartesian'

    def __post_init__(self) -> None:
        checks = [
            (isinstance(self.population_size, int) and self.population_size >= 2,
             'population_size must be an integer >= 2'),
            (isinstance(self.bits, int) and 1 <= self.bits <= 30, 'bits must be in 1..30'),
            (_is_probability(self.crossover_rate), 'crossover_rate must be in [0, 1]'),
            (_is_probability(self.mutation_rate), 'mutation_rate must be in [0, 1]'),
            (isinstance(self.generations, int) and self.generations >= 1,
             'generations must be an integer >= 1'),
            (self.selection in ('roulette', 'tournament'),
             "selection must be 'roulette' or 'tournament'"),
            (_is_real(self.selection_pressure) and 0.0 <= self.selection_pressure <= 20.0,
             'selection_pressure must be in [0, 20]'),
            (isinstance(self.tournament_size, int) and self.tournament_size >= 2,
             'tournament_size must be an integer >= 2'),
            (self.crossover in ('single_point', 'uniform'),
             "crossover must be 'single_point' or 'uniform'"),
            (isinstance(self.elitism, int) and 0 <= self.elitism < self.population_size,
             'elitism must be an integer in [0, population_size)'),
            (isinstance(self.gray_code, bool), 'gray_code must be true or false'),
            (isinstance(self.stagnation_generations, int) and self.stagnation_generations >= 0,
             'stagnation_generations must be an integer >= 0'),
            (_is_real(self.max_planning_time) and self.max_planning_time > 0,
             'max_planning_time must be a positive number of seconds'),
            (self.seed is None or (isinstance(self.seed, int) and self.seed >= 0),
             'seed must be a non-negative integer or null'),
            (self.path_space in ('cartesian', 'polar'),
             "path_space must be 'cartesian' or 'polar'"),
        ]
        for ok, message in checks:
            if not ok:
                raise ValueError(f'{message} (GA settings: {self})')

    def with_overrides(self, **overrides: object) -> 'GAConfig':
        """Return a copy with some settings changed; unknown names raise ``ValueError``."""
        known = {f.name for f in fields(self)}
        unknown = sorted(set(overrides) - known)
        if unknown:
            raise ValueError(f'unknown GA setting(s): {", ".join(unknown)}; '
                             f'known: {", ".join(sorted(known))}')
        return replace(self, **overrides)


def _is_real(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) \
        and not math.isnan(value)


def _is_probability(value: object) -> bool:
    return _is_real(value) and 0.0 <= value <= 1.0


#: ``paper``: the settings of Tian & Collins (2004), section 5. ``default``: our tuned GA (see
#: the README's benchmark): tournament selection, elitism, Gray code, uniform crossover, a
#: per-chromosome mutation rate near one bit, early stop on stagnation, a time budget, and
#: paths written in polar coordinates about the base.
PRESETS: dict[str, GAConfig] = {
    'paper': GAConfig(max_planning_time=60.0),
    'default': GAConfig(
        population_size=32, bits=12, crossover_rate=0.9, mutation_rate=0.03,
        generations=100, selection='tournament', tournament_size=2, crossover='uniform',
        elitism=2, gray_code=True, stagnation_generations=20, max_planning_time=5.0,
        path_space='polar'),
}


def gray_to_binary(bits: ArrayLike) -> BitArray:
    """
    Convert Gray-coded bit strings to plain binary, along the last axis (most significant first).

    :param bits: 0/1 array, shape ``(..., L)``.
    """
    return np.bitwise_xor.accumulate(np.asarray(bits, dtype=np.uint8), axis=-1)


def gene_integers(bits: ArrayLike, bits_per_gene: int, gray_code: bool = False) -> IntArray:
    """
    Read the decimal value ``B`` of every gene (most significant bit first).

    :param bits: chromosomes, shape ``(n, genes * bits_per_gene)``.
    :return: integers in ``0 .. 2^L - 1``, shape ``(n, genes)``.
    """
    bits = np.asarray(bits, dtype=np.uint8)
    genes = bits.reshape(bits.shape[0], -1, bits_per_gene)
    if gray_code:
        genes = gray_to_binary(genes)
    weights = 1 << np.arange(bits_per_gene - 1, -1, -1, dtype=np.int64)
    return genes.astype(np.int64) @ weights


def decode(bits: ArrayLike, bits_per_gene: int, lower: ArrayLike, upper: ArrayLike,
           gray_code: bool = False) -> FloatArray:
    """
    Decode chromosomes into parameters, ``x = Min + B (Max - Min) / (2^L - 1)`` (eq. 5).

    :param bits: chromosomes, shape ``(n, genes * bits_per_gene)``.
    :param lower: ``Min`` of every gene, shape ``(genes,)``.
    :param upper: ``Max`` of every gene, shape ``(genes,)``.
    :return: parameters, shape ``(n, genes)``.
    """
    integers = gene_integers(bits, bits_per_gene, gray_code)
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    return lower + integers * ((upper - lower) / float((1 << bits_per_gene) - 1))


def rank_order(cost: ArrayLike, violation: ArrayLike) -> IntArray:
    """
    Order indices best first: feasible (violation 0) by cost, then by violation and cost.

    :param cost: costs, shape ``(n,)``.
    :param violation: constraint violations (>= 0), shape ``(n,)``.
    """
    return np.lexsort((np.asarray(cost), np.asarray(violation)))


def rank_weights(n: int, pressure: float) -> FloatArray:
    """
    Roulette slot widths by rank, best first: ``w_i = exp(-s i / (n - 1))``.

    :param n: population size (>= 1).
    :param pressure: selection pressure ``s >= 0``; the best slot is ``e^s`` times the worst.
    :return: weights, shape ``(n,)``, decreasing from 1.
    """
    if n == 1:
        return np.ones(1)
    return np.exp(-pressure * np.arange(n, dtype=float) / (n - 1))


def roulette_select(rng: np.random.Generator, weights: ArrayLike, count: int) -> IntArray:
    """
    Spin a roulette wheel ``count`` times; slot ``i`` has width ``weights[i]``.

    :return: selected indices into ``weights``, shape ``(count,)``.
    """
    cumulative = np.cumsum(np.asarray(weights, dtype=float))
    spins = rng.random(count) * cumulative[-1]
    return np.minimum(np.searchsorted(cumulative, spins, side='right'), len(cumulative) - 1)


def tournament_select(rng: np.random.Generator, rank: ArrayLike, count: int,
                      size: int) -> IntArray:
    """
    Binary (or larger) tournaments: the best-ranked of ``size`` random entrants wins.

    :param rank: rank of every individual (0 = best), shape ``(n,)``.
    :return: selected indices, shape ``(count,)``.
    """
    rank = np.asarray(rank)
    entrants = rng.integers(0, len(rank), size=(count, size))
    winners = np.argmin(rank[entrants], axis=1)
    return entrants[np.arange(count), winners]


def single_point_crossover(rng: np.random.Generator, parents: ArrayLike,
                           rate: float) -> BitArray:
    """
    Cross consecutive pairs of parents at one random point each, with probability ``rate``.

    The cut is drawn uniformly among the ``length - 1`` positions between bits; the children
    swap everything after it. An odd last parent is copied.

    :param parents: chromosomes, shape ``(n, length)``.
    :return: children, shape ``(n, length)``.
    """
    children = np.array(parents, dtype=np.uint8, copy=True)
    pairs, length = children.shape[0] // 2, children.shape[1]
    if pairs == 0 or length < 2:
        return children
    crossed = rng.random(pairs) < rate
    cuts = rng.integers(1, length, size=pairs)
    swap = (np.arange(length) >= cuts[:, None]) & crossed[:, None]
    return _swap_pairs(children, swap)


def uniform_crossover(rng: np.random.Generator, parents: ArrayLike, rate: float) -> BitArray:
    """
    Cross consecutive pairs with probability ``rate``, swapping each bit on a fair coin.

    :param parents: chromosomes, shape ``(n, length)``.
    :return: children, shape ``(n, length)``.
    """
    children = np.array(parents, dtype=np.uint8, copy=True)
    pairs, length = children.shape[0] // 2, children.shape[1]
    if pairs == 0:
        return children
    crossed = rng.random(pairs) < rate
    swap = (rng.random((pairs, length)) < 0.5) & crossed[:, None]
    return _swap_pairs(children, swap)


def _swap_pairs(children: BitArray, swap: NDArray[np.bool_]) -> BitArray:
    pairs = swap.shape[0]
    first, second = children[0:2 * pairs:2], children[1:2 * pairs:2]
    delta = (first ^ second) & swap
    children[0:2 * pairs:2] = first ^ delta
    children[1:2 * pairs:2] = second ^ delta
    return children


def bit_flip_mutation(rng: np.random.Generator, population: ArrayLike, rate: float) -> BitArray:
    """
    Flip every bit independently with probability ``rate``.

    The number of flips is drawn from the binomial distribution and their positions uniformly
    without repetition, which is the same distribution as one coin per bit but draws a few
    dozen numbers instead of one per bit at the paper's rate.

    :param population: chromosomes, shape ``(n, length)``.
    :return: mutated copy, same shape.
    """
    mutated = np.array(population, dtype=np.uint8, copy=True)
    size = mutated.size
    flips = int(rng.binomial(size, rate)) if size else 0
    if flips > size // 4:
        return mutated ^ (rng.random(mutated.shape) < rate).astype(np.uint8)
    positions = np.unique(rng.integers(0, size, flips))
    while len(positions) < flips:
        extra = rng.integers(0, size, flips - len(positions))
        positions = np.unique(np.concatenate([positions, extra]))
    mutated.reshape(-1)[positions] ^= 1
    return mutated


@dataclass
class GAResult:
    """
    The outcome of one run of :func:`run_ga`.

    :ivar best: best parameters found, shape ``(genes,)``.
    :ivar best_cost: its cost.
    :ivar best_violation: its violation (0: feasible).
    :ivar candidates: the best distinct individuals seen, best first, shape ``(c, genes)``,
        with their costs and violations: fallbacks when a caller's final check refuses the best.
    :ivar best_history: best cost so far after each generation (inf while none is feasible).
    :ivar mean_history: mean cost of the feasible individuals of each generation (nan if none).
    :ivar feasible_history: fraction of feasible individuals in each generation.
    :ivar generations: generations evaluated.
    :ivar evaluations: individuals scored (population x generations).
    :ivar unique_evaluations: distinct chromosomes evaluated (a repeat reuses its score).
    :ivar snapshots: the best parameters so far after the generations asked for.
    :ivar stop_reason: ``'generations'``, ``'stagnation'``, ``'time'`` or ``'cancelled'``.
    :ivar elapsed: wall time (s).
    """

    best: FloatArray
    best_cost: float
    best_violation: float
    candidates: FloatArray
    candidate_costs: FloatArray
    candidate_violations: FloatArray
    best_history: list[float] = field(default_factory=list)
    mean_history: list[float] = field(default_factory=list)
    feasible_history: list[float] = field(default_factory=list)
    generations: int = 0
    evaluations: int = 0
    unique_evaluations: int = 0
    snapshots: dict[int, FloatArray] = field(default_factory=dict)
    stop_reason: str = 'generations'
    elapsed: float = 0.0

    @property
    def feasible(self) -> bool:
        """True when the best individual satisfies every constraint."""
        return self.best_violation == 0.0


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
           hall_of_fame: int = 8, snapshot_generations: Collection[int] = ()) -> GAResult:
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
    :return: the best individual ever seen and the run's history.
    """
    started = time.perf_counter()
    rng = rng if rng is not None else np.random.default_rng(config.seed)
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    n, length = config.population_size, lower.size * config.bits
    if length == 0:
        # Nothing to search (no interior point): the one candidate is evaluated once.
        n = 1
    population = rng.integers(0, 2, size=(n, length), dtype=np.uint8)
    weights = rank_weights(n, config.selection_pressure)
    fame = _HallOfFame(hall_of_fame)
    result = GAResult(best=np.zeros(lower.size), best_cost=math.inf, best_violation=math.inf,
                      candidates=np.zeros((0, lower.size)), candidate_costs=np.zeros(0),
                      candidate_violations=np.zeros(0))
    best_key = (math.inf, math.inf)
    last_improvement = 0

    def decode_population(bits: BitArray) -> FloatArray:
        return decode(bits, config.bits, lower, upper, config.gray_code)

    evaluate_population = _CachedEvaluator(evaluate, decode_population)

    for generation in range(1, config.generations + 1):
        cost, violation = evaluate_population(population)
        result.evaluations += len(population)
        result.unique_evaluations = evaluate_population.unique
        order = rank_order(cost, violation)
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


class _CachedEvaluator:
    """
    Evaluate each distinct chromosome once per run.

    Roulette selection copies fit chromosomes many times and the paper's low crossover and
    mutation rates leave about half of the children identical to a parent, so most of a
    generation has been scored before; the cost is a pure function of the chromosome.
    """

    def __init__(self, evaluate: Evaluator, decode_population: Callable[[BitArray], FloatArray],
                 max_entries: int = 200_000) -> None:
        self.evaluate = evaluate
        self.decode_population = decode_population
        self.max_entries = max_entries
        self.index: dict[bytes, int] = {}
        # Scores in arrays that double when full: converting a growing list every generation
        # would cost time quadratic in the run's length.
        self.scores = np.empty((1024, 2))
        self.unique = 0

    def __call__(self, population: BitArray) -> tuple[FloatArray, FloatArray]:
        packed = np.ascontiguousarray(np.packbits(population, axis=1))
        # One C call turns every packed row into a hashable bytes key.
        keys = packed.view(np.dtype((np.void, packed.shape[1]))).ravel().tolist() \
            if packed.shape[1] else [b''] * len(packed)
        fresh: dict[bytes, int] = {}
        for i, key in enumerate(keys):
            if key not in self.index and key not in fresh:
                fresh[key] = i
        if fresh:
            if len(self.index) + len(fresh) > self.max_entries:
                self.index.clear()
            rows = np.fromiter(fresh.values(), dtype=np.int64, count=len(fresh))
            cost, violation = self.evaluate(self.decode_population(population[rows]))
            start = len(self.index)
            stop = start + len(fresh)
            if stop > len(self.scores):
                grown = np.empty((max(2 * len(self.scores), stop), 2))
                grown[:start] = self.scores[:start]
                self.scores = grown
            self.scores[start:stop, 0] = cost
            self.scores[start:stop, 1] = violation
            self.index.update(zip(fresh, range(start, stop)))
            self.unique += len(fresh)
        where = np.fromiter(map(self.index.__getitem__, keys), dtype=np.int64, count=len(keys))
        scores = self.scores[where]
        return scores[:, 0], scores[:, 1]


def _next_generation(rng: np.random.Generator, population: BitArray, order: IntArray,
                     weights: FloatArray, config: GAConfig) -> BitArray:
    """Reproduction, crossover and mutation (Fig. 4), with optional elitism."""
    n = len(population)
    if config.selection == 'roulette':
        parents = order[roulette_select(rng, weights, n)]
    else:
        rank = np.empty(n, dtype=np.int64)
        rank[order] = np.arange(n)
        parents = tournament_select(rng, rank, n, config.tournament_size)
    crossover = single_point_crossover if config.crossover == 'single_point' \
        else uniform_crossover
    children = bit_flip_mutation(rng, crossover(rng, population[parents],
                                                config.crossover_rate), config.mutation_rate)
    if config.elitism:
        children[:config.elitism] = population[order[:config.elitism]]
    return children
