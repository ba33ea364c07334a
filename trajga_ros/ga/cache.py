"""
The GA's evaluation cache: each distinct chromosome is scored once per run.

Roulette selection copies fit chromosomes many times and the paper's low crossover and mutation
rates leave about half of the children identical to a parent, so most of a generation has been
scored before; the cost is a pure function of the chromosome.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BitArray = NDArray[np.uint8]

#: ``evaluate(values) -> (cost, violation)``: values ``(n, genes)``, both outputs ``(n,)``.
Evaluator = Callable[[FloatArray], tuple[FloatArray, FloatArray]]

#: Most chromosomes a cache remembers by default: 200,000 keys of a few dozen bytes and their
#: scores take some tens of megabytes.
MAX_ENTRIES = 200_000


class EvaluationCache:
    """
    Score populations of chromosomes, each distinct chromosome once.

    :param evaluate: the cost and violation of decoded parameters.
    :param decode_population: chromosomes ``(n, length)`` to parameters ``(n, genes)``.
    :param max_entries: most chromosomes remembered (default :data:`MAX_ENTRIES`); when a
        generation would exceed it, the cache is emptied first and that generation is scored
        afresh.
    :ivar unique: chromosomes scored so far (a chromosome scored again after the cache was
        emptied counts again).
    """

    def __init__(self, evaluate: Evaluator, decode_population: Callable[[BitArray], FloatArray],
                 max_entries: int | None = None) -> None:
        self.evaluate = evaluate
        self.decode_population = decode_population
        self.max_entries = MAX_ENTRIES if max_entries is None else max_entries
        self.index: dict[bytes, int] = {}
        # Scores in arrays that double when full: converting a growing list every generation
        # would cost time quadratic in the run's length.
        self.scores = np.empty((1024, 2))
        self.unique = 0

    def __call__(self, population: BitArray) -> tuple[FloatArray, FloatArray]:
        """
        Cost and violation of every chromosome of ``population`` (shape ``(n, length)``).

        :return: ``(cost, violation)``, each of shape ``(n,)``.
        """
        packed = np.ascontiguousarray(np.packbits(population, axis=1))
        # One C call turns every packed row into a hashable bytes key.
        keys = packed.view(np.dtype((np.void, packed.shape[1]))).ravel().tolist() \
            if packed.shape[1] else [b''] * len(packed)
        fresh = self._unseen(keys)
        if fresh and len(self.index) + len(fresh) > self.max_entries:
            # Emptied, the cache no longer knows the chromosomes it had seen: every distinct
            # one of this generation is fresh again (they were once looked up and not found).
            self.index.clear()
            fresh = self._unseen(keys)
        if fresh:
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

    def _unseen(self, keys: list[bytes]) -> dict[bytes, int]:
        """Map every distinct key the cache does not hold to its first row."""
        fresh: dict[bytes, int] = {}
        for i, key in enumerate(keys):
            if key not in self.index and key not in fresh:
                fresh[key] = i
        return fresh
