"""
The GA run with its generation loop compiled (:mod:`trajga_ros.fast.ga_loop`).

The same algorithm as :func:`trajga_ros.ga.engine.run_ga_reference`, its state in arrays: the
kernel runs a chunk of generations and returns; here the clock, ``should_stop``,
``on_generation`` (once for each generation of the chunk) and the snapshots are served, the
evaluation cache grown (or, at :data:`trajga_ros.ga.cache.MAX_ENTRIES`, emptied), and the next
chunk started. Chunks grow while they take under :data:`CHUNK_SECONDS` and never reach past the
time left, so a run overshoots its budget by about one generation, as the reference does.
"""

from __future__ import annotations

import time
from typing import Callable, Collection

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.fast import ga_kernel as op
from trajga_ros.fast.ga_loop import rehash, run_generations
from trajga_ros.fast.ga_state import LoopState
from trajga_ros.fast.interface import ScoreSpec
from trajga_ros.ga import operators
from trajga_ros.ga.cache import MAX_ENTRIES
from trajga_ros.ga.coding import decode, initial_population
from trajga_ros.ga.config import GAConfig
from trajga_ros.ga.result import GAResult, STAGNATION_TOLERANCE

FloatArray = NDArray[np.float64]

#: A chunk of generations grows (doubling, up to :data:`MAX_CHUNK`) while it takes less than
#: this (s): Python's part then costs a few per cent of a generation's time, at most.
CHUNK_SECONDS = 1e-3
MAX_CHUNK = 64
STOP_REASONS = {op.LAST_GENERATION: 'generations', op.STAGNATED: 'stagnation'}


class _Run:
    """The arrays of one run: population, cache, hall of fame, history, counters."""

    def __init__(self, population: NDArray[np.uint8], config: GAConfig, lower: FloatArray,
                 upper: FloatArray, hall_of_fame: int, seed: int) -> None:
        n, length = population.shape
        self.population = population
        self.children = np.empty_like(population)
        #: Every individual's cache entry, -1 where not known (yet, or since the cache emptied).
        self.entry_of = np.full(n, -1, dtype=np.int64)
        self.order = np.arange(n, dtype=np.int64)
        self.cost, self.violation = np.zeros(n), np.zeros(n)
        self.state = op.seed_state(seed)
        words = max(1, (length + 63) // 64)
        capacity = min(MAX_ENTRIES, max(n, min(n * config.generations, 32 * n, 8192)))
        self.keys = np.zeros((capacity, words), dtype=np.uint64)
        self.scores = np.zeros((capacity, 2))
        self.table = np.full(_table_size(capacity), -1, dtype=np.int64)
        size = max(1, hall_of_fame)
        self.fame_bits = np.zeros((size, length), dtype=np.uint8)
        self.fame_words = np.zeros((size, words), dtype=np.uint64)
        self.fame_scores = np.zeros((size, 2))
        # Grown as the run goes (step): a budget of a million generations costs no memory
        # until it is used.
        self.history = np.zeros((min(config.generations, 1024), 3))
        self.counters = np.zeros(5, dtype=np.int64)
        self.best = np.array([np.inf, np.inf])
        self.ga_int = np.array([
            n, length, config.bits, config.gray_code, config.generations,
            config.selection == 'tournament', config.tournament_size,
            config.crossover == 'uniform', config.elitism, config.stagnation_generations,
            size], dtype=np.int64)
        self.ga_float = np.array([config.crossover_rate, config.mutation_rate,
                                  STAGNATION_TOLERANCE])
        self.lower = lower
        # As decode: x = Min + B * ((Max - Min) / (2^L - 1)), the same rounding.
        self.scale = (upper - lower) / float((1 << config.bits) - 1)
        self.cumulative = np.cumsum(operators.rank_weights(n, config.selection_pressure))
        # The arrays as the kernel takes them, checked once; rebuilt when one is replaced.
        self._state: LoopState | None = None

    def make_room(self) -> None:
        """Double the cache (up to MAX_ENTRIES), or empty it when it is that large already."""
        entries, n = int(self.counters[op.ENTRIES]), len(self.population)
        capacity = len(self.keys)
        if capacity >= MAX_ENTRIES or entries + n > MAX_ENTRIES:
            self.counters[op.ENTRIES] = 0
            self.table[:] = -1
            self.entry_of[:] = -1
            if capacity < n:
                self._resize(n, 0)
            return
        self._resize(min(MAX_ENTRIES, max(2 * capacity, entries + n)), entries)

    def _resize(self, capacity: int, entries: int) -> None:
        keys = np.zeros((capacity, self.keys.shape[1]), dtype=np.uint64)
        scores = np.zeros((capacity, 2))
        keys[:entries], scores[:entries] = self.keys[:entries], self.scores[:entries]
        self.keys, self.scores = keys, scores
        self.table = np.full(_table_size(capacity), -1, dtype=np.int64)
        self._state = None
        rehash(self.table, self.keys, entries)

    def step(self, first: int, last: int, spec: ScoreSpec) -> int:
        """Run generations ``first .. last``; return the kernel's code."""
        if last > len(self.history):
            grown = np.zeros((max(last, 2 * len(self.history)), 3))
            grown[:len(self.history)] = self.history
            self.history = grown
            self._state = None
        if self._state is None:
            self._state = LoopState(
                population=self.population, children=self.children, entry_of=self.entry_of,
                order=self.order, cost=self.cost, violation=self.violation, random=self.state,
                keys=self.keys, scores=self.scores, table=self.table, fame_bits=self.fame_bits,
                fame_words=self.fame_words, fame_scores=self.fame_scores, history=self.history,
                counters=self.counters, best=self.best, settings=self.ga_int,
                rates=self.ga_float, lower=self.lower, scale=self.scale,
                cumulative=self.cumulative)
        return run_generations(first, last, self._state, spec)


def _table_size(capacity: int) -> int:
    """Size a hash table: a power of two, at least twice the entries (short probes)."""
    return 1 << max(4, (2 * capacity - 1).bit_length())


def run_ga_compiled(spec: ScoreSpec, lower: ArrayLike, upper: ArrayLike,
                    config: GAConfig, rng: np.random.Generator | None = None, *,
                    should_stop: Callable[[], bool] | None = None,
                    on_generation: Callable[[int, float, bool, float], None] | None = None,
                    hall_of_fame: int = 8, snapshot_generations: Collection[int] = (),
                    seeds: ArrayLike | None = None) -> GAResult:
    """
    :func:`trajga_ros.ga.engine.run_ga`, compiled (the module docstring).

    :param spec: how the kernels score a candidate (``run_ga``'s ``kernel``); the other
        parameters are ``run_ga``'s.
    """
    started = time.perf_counter()
    rng = rng if rng is not None else np.random.default_rng(config.seed)
    # Writable and contiguous: the one type the loop is compiled for.
    lower = np.require(np.reshape(lower, -1), np.float64, ['C', 'W', 'A'])
    upper = np.require(np.reshape(upper, -1), np.float64, ['C', 'W', 'A'])
    population = initial_population(rng, config, lower, upper, seeds)
    run = _Run(population, config, lower, upper, hall_of_fame, int(rng.integers(0, 2 ** 63)))
    snapshots = sorted(g for g in set(snapshot_generations) if 1 <= g <= config.generations)
    result = GAResult(best=np.zeros(lower.size), candidates=np.zeros((0, lower.size)),
                      compiled=True)
    # The first chunk is one generation: a cancel or a tiny budget stops after it, as in the
    # reference.
    first, chunk, reason = 1, 1, ''
    while not reason:
        last = min([first + chunk - 1, config.generations]
                   + [g for g in snapshots if g >= first][:1])
        chunk_started = time.perf_counter()
        code = run.step(first, last, spec)
        if code == op.CACHE_FULL:
            # The generations before the one that needed room are done: served below.
            run.make_room()
        done = int(run.counters[op.DONE])
        now = time.perf_counter()
        if done in snapshots:
            result.snapshots[done] = _decode(run.fame_bits[:1], config, lower, upper)[0]
        if on_generation is not None:
            for g in range(first, done + 1):
                # The generations of a chunk took about equal shares of its time.
                share = (g - first + 1) / (done - first + 1)
                best = float(run.history[g - 1, 0])
                on_generation(g, best, bool(np.isfinite(best)),
                              chunk_started - started + share * (now - chunk_started))
        elapsed = time.perf_counter() - started
        reason = STOP_REASONS.get(code, '')
        if not reason and should_stop is not None and should_stop():
            reason = 'cancelled'
        if not reason and elapsed >= config.max_planning_time:
            reason = 'time'
        per_generation = (now - chunk_started) / max(1, done - first + 1)
        if now - chunk_started < CHUNK_SECONDS:
            chunk = min(MAX_CHUNK, 2 * chunk)
        left = (config.max_planning_time - elapsed) / max(per_generation, 1e-9)
        chunk = int(max(1, min(chunk, left)))
        first = done + 1
    return _finish(result, run, config, lower, upper, reason, started)


def _decode(bits: NDArray[np.uint8], config: GAConfig, lower: FloatArray,
            upper: FloatArray) -> FloatArray:
    return decode(bits, config.bits, lower, upper, config.gray_code)


def _finish(result: GAResult, run: _Run, config: GAConfig, lower: FloatArray,
            upper: FloatArray, reason: str, started: float) -> GAResult:
    """Fill the result from the run's arrays, as the reference does."""
    done = int(run.counters[op.DONE])
    count = int(run.counters[op.FAME_COUNT])
    result.generations = done
    result.evaluations = done * len(run.population)
    result.unique_evaluations = int(run.counters[op.UNIQUE])
    result.best_history = run.history[:done, 0].tolist()
    result.mean_history = run.history[:done, 1].tolist()
    result.feasible_history = run.history[:done, 2].tolist()
    result.stop_reason = reason
    result.candidates = _decode(run.fame_bits[:count], config, lower, upper)
    result.candidate_violations = run.fame_scores[:count, 0].copy()
    result.candidate_costs = run.fame_scores[:count, 1].copy()
    result.best = result.candidates[0]
    result.best_violation = float(result.candidate_violations[0])
    result.best_cost = float(result.candidate_costs[0])
    result.elapsed = time.perf_counter() - started
    return result
