"""
The genetic operators of Tian & Collins (2004), Fig. 4: ranking, selection, crossover, mutation.

Reproduction is a roulette wheel over exponential rank weights, ``w_i = exp(-s i / (n - 1))``
for the candidate of rank ``i`` (0 = best): the paper does not say how a cost becomes a slot
width; ranks make the wheel independent of the scale of the cost and of the penalty given to
infeasible paths, and with ``s = selection_pressure = 4`` the best slot is ``e^4 = 55`` times the
worst (linear ranking cannot exceed 2 times the average, which proved too weak for the paper's
settings: see the README's benchmark). Tournaments are the alternative. Crossover is
single-point (the paper) or uniform; mutation flips each bit independently. Every function
draws from the ``numpy.random.Generator`` it is given and works on a whole population.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]
BitArray = NDArray[np.uint8]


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
