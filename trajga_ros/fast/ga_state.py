"""
The state of one compiled GA run, as :func:`trajga_ros.fast.ga_loop.run_generations` takes it.

Every array is checked for dtype, shape and layout once, when the state is built
(:func:`~trajga_ros.fast.interface.check_array`), not on every call of the loop.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from trajga_ros.fast import ga_kernel as op
from trajga_ros.fast.interface import check_array


@dataclass(frozen=True)
class LoopState:
    """
    The arrays of one compiled GA run, checked for dtype, shape and layout when built.

    ``n`` individuals of ``length`` bits; ``genes`` parameters; a cache of ``capacity`` entries
    of ``words`` 64-bit words; a hall of fame of ``fame`` entries. Build a new one (with
    :func:`dataclasses.replace`) when an array is replaced by a larger one.

    :ivar population: the chromosomes, ``(n, length)`` uint8; ``children`` the same shape.
    :ivar entry_of: every individual's cache entry (-1: unknown), ``(n,)`` int64.
    :ivar order: the ranking, best first, ``(n,)`` int64.
    :ivar cost: ``(n,)`` float64 (rad); ``violation`` likewise (0: feasible).
    :ivar random: the xoshiro256** state, ``(4,)`` uint64.
    :ivar keys: the cache's packed chromosomes, ``(capacity, words)`` uint64.
    :ivar scores: their ``(cost, violation)``, ``(capacity, 2)`` float64.
    :ivar table: the hash table (entry or -1), a power of two long, int64.
    :ivar fame_bits: ``(fame, length)`` uint8; ``fame_words`` ``(fame, words)`` uint64;
        ``fame_scores`` ``(fame, 2)`` float64 (violation, cost).
    :ivar history: per generation: best feasible cost, mean feasible cost, feasible fraction,
        ``(generations, 3)`` float64.
    :ivar counters: :data:`~trajga_ros.fast.ga_kernel.ENTRIES` ... ``DONE``, ``(5,)`` int64.
    :ivar best: ``(violation, cost)`` of the best individual so far, ``(2,)`` float64.
    :ivar settings: the integer settings, indexed by ``ga_kernel.N`` ... ``FAME``, ``(11,)``.
    :ivar rates: crossover rate, mutation rate, stagnation tolerance, ``(3,)`` float64.
    :ivar lower: each gene's ``Min``, ``(genes,)`` float64; ``scale`` its step (eq. 5).
    :ivar cumulative: the cumulative rank weights of the roulette, ``(n,)`` float64.
    """

    population: np.ndarray
    children: np.ndarray
    entry_of: np.ndarray
    order: np.ndarray
    cost: np.ndarray
    violation: np.ndarray
    random: np.ndarray
    keys: np.ndarray
    scores: np.ndarray
    table: np.ndarray
    fame_bits: np.ndarray
    fame_words: np.ndarray
    fame_scores: np.ndarray
    history: np.ndarray
    counters: np.ndarray
    best: np.ndarray
    settings: np.ndarray
    rates: np.ndarray
    lower: np.ndarray
    scale: np.ndarray
    cumulative: np.ndarray

    def __post_init__(self) -> None:
        """Check every array (:func:`~trajga_ros.fast.interface.check_array`)."""
        n, length = check_array('population', self.population, np.uint8, 2).shape
        capacity, words = check_array('keys', self.keys, np.uint64, 2).shape
        fame = check_array('fame_bits', self.fame_bits, np.uint8, 2, (None, length)).shape[0]
        genes = check_array('lower', self.lower, np.float64, 1).shape[0]
        check_array('children', self.children, np.uint8, 2, (n, length))
        for name in ('entry_of', 'order'):
            check_array(name, getattr(self, name), np.int64, 1, (n,))
        for name in ('cost', 'violation', 'cumulative'):
            check_array(name, getattr(self, name), np.float64, 1, (n,))
        check_array('random', self.random, np.uint64, 1, (4,))
        check_array('scores', self.scores, np.float64, 2, (capacity, 2))
        table = check_array('table', self.table, np.int64, 1)
        if len(table) < 2 * capacity or len(table) & (len(table) - 1):
            raise ValueError(f'the hash table must be a power of two >= 2 x {capacity} long, '
                             f'got {len(table)}')
        check_array('fame_words', self.fame_words, np.uint64, 2, (fame, words))
        check_array('fame_scores', self.fame_scores, np.float64, 2, (fame, 2))
        check_array('history', self.history, np.float64, 2, (None, 3))
        check_array('counters', self.counters, np.int64, 1, (5,))
        check_array('best', self.best, np.float64, 1, (2,))
        check_array('settings', self.settings, np.int64, 1, (op.FAME + 1,))
        check_array('rates', self.rates, np.float64, 1, (op.TOLERANCE + 1,))
        check_array('scale', self.scale, np.float64, 1, (genes,))
        if words < max(1, (length + 63) // 64) or genes * self.settings[op.BITS] != length:
            raise ValueError(f'{length} bits do not fit {words} words or {genes} genes')
