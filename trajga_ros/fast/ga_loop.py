"""
The compiled generation loop: evaluation through a cache, ranking, hall of fame, reproduction.

:func:`run_generations` runs generations ``first .. last`` of one GA run whose whole state lives
in arrays the caller keeps (:mod:`trajga_ros.ga.compiled`), so that a run can return to Python
every few generations (the clock, ``should_stop``, progress, snapshots) and go on where it
stopped. The operators are :mod:`trajga_ros.fast.ga_kernel`'s. The state travels as a
:class:`~trajga_ros.fast.ga_state.LoopState` and the scoring as a
:class:`~trajga_ros.fast.interface.ScoreSpec`, each checked when it is built.
"""

from __future__ import annotations

import numba
import numpy as np
from trajga_ros.fast import ga_kernel as op
from trajga_ros.fast.ga_kernel import (
    CACHE_FULL,
    CHUNK_END,
    DONE,
    ENTRIES,
    FAME_COUNT,
    LAST_GENERATION,
    LAST_IMPROVEMENT,
    STAGNATED,
    UNIQUE,
)
from trajga_ros.fast.ga_state import LoopState
from trajga_ros.fast.interface import ScoreSpec
from trajga_ros.fast.population import score

_MIX = np.uint64(0x9E3779B97F4A7C15)


@numba.njit(cache=True)
def pack(bits: np.ndarray, words: np.ndarray) -> np.uint64:
    """Pack a chromosome's bits into 64-bit words; return their hash."""
    length = bits.shape[0]
    for w in range(words.shape[0]):
        word = np.uint64(0)
        for b in range(64 * w, min(length, 64 * w + 64)):
            word = (word << np.uint64(1)) | np.uint64(bits[b])
        words[w] = word
    h = np.uint64(words.shape[0])
    for w in range(words.shape[0]):
        h = (h ^ words[w]) * _MIX
        h ^= h >> np.uint64(29)
    return h


@numba.njit(cache=True)
def lookup(table: np.ndarray, keys: np.ndarray, words: np.ndarray, h: np.uint64) -> int:
    """Find the table slot of a packed chromosome: its entry's, or the empty one to take."""
    mask = table.shape[0] - 1
    slot = np.int64(h & np.uint64(mask))
    while True:
        entry = table[slot]
        if entry < 0:
            return slot
        same = True
        for w in range(words.shape[0]):
            if keys[entry, w] != words[w]:
                same = False
                break
        if same:
            return slot
        slot = (slot + 1) & mask


@numba.njit(cache=True, nogil=True)
def rehash(table: np.ndarray, keys: np.ndarray, count: int) -> None:
    """Fill an empty table with the first ``count`` entries of ``keys``."""
    for e in range(count):
        h = np.uint64(keys.shape[1])
        for w in range(keys.shape[1]):
            h = (h ^ keys[e, w]) * _MIX
            h ^= h >> np.uint64(29)
        table[lookup(table, keys, keys[e], h)] = e


@numba.njit(cache=True)
def offer(population, keys, entry_of, cost, violation, order, fame_bits, fame_words,
          fame_scores, counters) -> None:
    """
    Keep the best distinct chromosomes seen, sorted, ties in the order they came.

    :param keys: the cache's packed chromosomes; ``entry_of`` every individual's entry there.
    """
    size = fame_bits.shape[0]
    words = keys.shape[1]
    for r in range(min(size, order.shape[0])):
        i = order[r]
        packed = keys[entry_of[i]]
        count = counters[FAME_COUNT]
        known = False
        for f in range(count):
            same = True
            for w in range(words):
                if fame_words[f, w] != packed[w]:
                    same = False
                    break
            if same:
                known = True
                break
        if known:
            continue
        v, c = violation[i], cost[i]
        where = count
        while where > 0 and op._before(v, c, fame_scores[where - 1, 0], fame_scores[where - 1, 1]):
            where -= 1
        if where >= size:
            continue
        for f in range(min(count, size - 1), where, -1):
            fame_bits[f] = fame_bits[f - 1]
            fame_words[f] = fame_words[f - 1]
            fame_scores[f] = fame_scores[f - 1]
        fame_bits[where] = population[i]
        fame_words[where] = packed
        fame_scores[where, 0], fame_scores[where, 1] = v, c
        counters[FAME_COUNT] = min(count + 1, size)


@numba.njit(cache=True)
def copy(target: np.ndarray, source: np.ndarray) -> None:
    """Copy a 1-d array element by element: numba's slice assignment costs several times more."""
    for i in range(source.shape[0]):
        target[i] = source[i]


@numba.njit(cache=True)
def breed(state, population, children, order, cumulative, guide, ga_int, ga_float, entry_of,
          child_entry) -> None:
    """
    Breed the next generation (``engine._next_generation``) into ``population``.

    :param entry_of: every individual's cache entry (-1: unknown), updated for the children:
        a child equal to its parent keeps the parent's, a changed one gets -1.
    """
    n, length = population.shape
    rank = np.empty(n, dtype=np.int64)
    for r in range(n):
        rank[order[r]] = r
    for c in range(n):
        if ga_int[op.TOURNAMENT]:
            winner = op.below(state, n)
            for _ in range(1, ga_int[op.TOURNAMENT_SIZE]):
                entrant = op.below(state, n)
                if rank[entrant] < rank[winner]:
                    winner = entrant
        else:
            winner = order[op.pick_guided(cumulative, guide,
                                          op.uniform(state) * cumulative[-1])]
        copy(children[c], population[winner])
        child_entry[c] = entry_of[winner]
    rate = ga_float[op.CROSSOVER_RATE]
    for p in range(n // 2):
        if op.uniform(state) >= rate:
            continue
        first, second = children[2 * p], children[2 * p + 1]
        changed = False
        if ga_int[op.UNIFORM]:
            for b in range(length):
                if op.uniform(state) < 0.5 and first[b] != second[b]:
                    first[b], second[b] = second[b], first[b]
                    changed = True
        elif length >= 2:
            cut = 1 + op.below(state, length - 1)
            for b in range(cut, length):
                if first[b] != second[b]:
                    changed = True
                    break
            op.cross_single_point(first, second, cut)
        if changed:
            child_entry[2 * p] = child_entry[2 * p + 1] = -1
    op.mutate(state, children, ga_float[op.MUTATION_RATE], child_entry)
    for e in range(ga_int[op.ELITISM]):
        copy(children[e], population[order[e]])
        child_entry[e] = entry_of[order[e]]
    copy(population.reshape(population.size), children.reshape(children.size))
    entry_of[:] = child_entry


@numba.njit(cache=True, nogil=True)
def _run_generations(first, last, population, children, entry_of, order, cost, violation,
                    state, keys, scores, table, fame_bits, fame_words, fame_scores, history,
                    counters, best,
                    ga_int, ga_float, lower, scale, cumulative, weights, end_weights, fspec,
                    ispec, obstacles, radii) -> int:
    """
    Run generations ``first .. last`` (1-based) of a GA run; the state arrays are updated.

    :param best: ``(violation, cost)`` of the best individual so far.
    :param history: per generation: best feasible cost so far (inf: none), mean feasible cost
        (NaN: none), feasible fraction; shape ``(generations, 3)``.
    :return: :data:`CHUNK_END` after ``last``, :data:`LAST_GENERATION`, :data:`STAGNATED`, or
        :data:`CACHE_FULL` before a generation the cache may not hold (grow it, call again).
    """
    n, length = population.shape
    samples = weights.shape[0]
    k = lower.shape[0] // 2
    lengths = np.array([fspec[5], fspec[6]])
    kx, ky = np.empty(k + 2), np.empty(k + 2)
    x, y = np.empty(samples), np.empty(samples)
    q1, q2 = np.empty(samples), np.empty(samples)
    valid = np.empty(samples, dtype=np.bool_)
    safe = np.empty(samples - 1, dtype=np.bool_)
    trig = np.empty((4, samples))
    values = np.empty(lower.shape[0])
    words = np.empty(keys.shape[1], dtype=np.uint64)
    child_entry = np.empty(n, dtype=np.int64)
    guide = op.roulette_guide(cumulative, 4 * n)
    for generation in range(first, last + 1):
        if counters[ENTRIES] + n > keys.shape[0]:
            return CACHE_FULL
        if generation > 1:
            breed(state, population, children, order, cumulative, guide, ga_int, ga_float,
                  entry_of, child_entry)
        for i in range(n):
            if entry_of[i] >= 0:
                # Unchanged from its parent: the parent's score, no lookup.
                cost[i], violation[i] = scores[entry_of[i], 0], scores[entry_of[i], 1]
                continue
            slot = lookup(table, keys, words, pack(population[i], words))
            entry = table[slot]
            if entry < 0:
                entry = counters[ENTRIES]
                op.decode_row(population[i], ga_int[op.BITS], ga_int[op.GRAY] != 0, lower,
                              scale, values)
                scores[entry, 0], scores[entry, 1] = score(
                    values, weights, end_weights, fspec, ispec, obstacles, radii, lengths,
                    kx, ky, x, y, q1, q2, valid, safe, trig)
                keys[entry] = words
                table[slot] = entry
                counters[ENTRIES] += 1
                counters[UNIQUE] += 1
            entry_of[i] = entry
            cost[i], violation[i] = scores[entry, 0], scores[entry, 1]
        op.rank_order(cost, violation, order)
        offer(population, keys, entry_of, cost, violation, order, fame_bits, fame_words,
              fame_scores, counters)
        top = order[0]
        # A lower (violation, cost), as the reference's tuple comparison: NaN never improves.
        if violation[top] < best[0] or (violation[top] == best[0] and cost[top] < best[1]):
            if best[0] > 0 or cost[top] < best[1] * (1.0 - ga_float[op.TOLERANCE]):
                counters[LAST_IMPROVEMENT] = generation
            best[0], best[1] = violation[top], cost[top]
        total, feasible = 0.0, 0
        for i in range(n):
            if violation[i] == 0:
                total += cost[i]
                feasible += 1
        history[generation - 1, 0] = best[1] if best[0] == 0 else np.inf
        history[generation - 1, 1] = total / feasible if feasible else np.nan
        history[generation - 1, 2] = feasible / n
        counters[DONE] = generation
        if generation == ga_int[op.GENERATIONS]:
            return LAST_GENERATION
        if ga_int[op.STAGNATION] and best[0] == 0 \
                and generation - counters[LAST_IMPROVEMENT] >= ga_int[op.STAGNATION]:
            return STAGNATED
    return CHUNK_END


def run_generations(first: int, last: int, state: LoopState, spec: ScoreSpec) -> int:
    """
    Run generations ``first .. last`` (1-based) of a GA run; the state's arrays are updated.

    :param state: the run's arrays (checked when built).
    :param spec: how candidates are scored (checked when built,
        :meth:`~trajga_ros.fast.interface.ScoreSpec.checked`).
    :return: :data:`CHUNK_END` after ``last``, :data:`LAST_GENERATION`, :data:`STAGNATED`, or
        :data:`CACHE_FULL` before a generation the cache may not hold (grow it, call again).
    """
    if not isinstance(state, LoopState) or not isinstance(spec, ScoreSpec):
        raise TypeError('run_generations takes a LoopState and a ScoreSpec')
    if not 1 <= first <= last or last > len(state.history):
        raise ValueError(f'generations {first} .. {last} are not within 1 .. '
                         f'{len(state.history)} (the length of the history)')
    return _run_generations(
        first, last, state.population, state.children, state.entry_of, state.order, state.cost,
        state.violation, state.random, state.keys, state.scores, state.table, state.fame_bits,
        state.fame_words, state.fame_scores, state.history, state.counters, state.best,
        state.settings, state.rates, state.lower, state.scale, state.cumulative, spec.weights,
        spec.end_weights, spec.fspec, spec.ispec, spec.obstacles, spec.radii)
