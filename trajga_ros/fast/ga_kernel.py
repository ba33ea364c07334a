"""
The GA's operators, compiled, for the loop of :func:`trajga_ros.ga.engine.run_ga` in one kernel.

Each generation is the reference's (:mod:`trajga_ros.ga.engine`, :mod:`trajga_ros.ga.operators`):
reproduction by the rank-weighted roulette (or tournaments), single-point (or uniform) crossover
of consecutive pairs, independent bit flips, optional elitism; each distinct chromosome is
decoded (eq. 5) and scored (:func:`trajga_ros.fast.population.score`) once, through an
open-addressing hash table of the packed chromosomes; ranking, the hall of fame, the history and
the stagnation rule as in the reference (the loop: :mod:`trajga_ros.fast.ga_loop`). Randomness
comes from a xoshiro256** generator whose state is an array the caller seeds, so equal seeds
give identical runs (not the numpy engine's random stream). The kernel returns to Python at the
end of a chunk of generations, when the run ends, or when its cache needs room; Python polls the
clock and ``should_stop`` there (:mod:`trajga_ros.ga.compiled`). The operators taking ready
random numbers (``pick_roulette``, ``cross_single_point``, ...) are what the tests hold against
the reference.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# ga_int: population, chromosome length, bits per gene, Gray code, generations, tournament
# selection, tournament size, uniform crossover, elitism, stagnation generations, hall of fame.
N, LENGTH, BITS, GRAY, GENERATIONS, TOURNAMENT, TOURNAMENT_SIZE = range(7)
UNIFORM, ELITISM, STAGNATION, FAME = range(7, 11)
# ga_float: crossover rate, mutation rate, stagnation tolerance.
CROSSOVER_RATE, MUTATION_RATE, TOLERANCE = range(3)
# counters: cache entries, unique evaluations, last improvement, hall-of-fame entries, last
# generation evaluated.
ENTRIES, UNIQUE, LAST_IMPROVEMENT, FAME_COUNT, DONE = range(5)
#: Return codes: end of the chunk, last generation, stagnation, the cache needs room.
CHUNK_END, LAST_GENERATION, STAGNATED, CACHE_FULL = range(4)

_M1 = np.uint64(0x9E3779B97F4A7C15)


@numba.njit(cache=True)
def _rotl(x: np.uint64, k: int) -> np.uint64:
    return (x << np.uint64(k)) | (x >> np.uint64(64 - k))


@numba.njit(cache=True)
def seed_state(seed: int) -> np.ndarray:
    """Make a xoshiro256** state from a seed by splitmix64, shape ``(4,)`` uint64."""
    state = np.empty(4, dtype=np.uint64)
    z = np.uint64(seed)
    for i in range(4):
        z = z + _M1
        x = z
        x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
        x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
        state[i] = x ^ (x >> np.uint64(31))
    return state


@numba.njit(cache=True)
def uniform(state: np.ndarray) -> float:
    """Draw the next number of the generator, uniform in ``[0, 1)`` (53 bits)."""
    s0, s1, s2, s3 = state[0], state[1], state[2], state[3]
    result = _rotl(s1 * np.uint64(5), 7) * np.uint64(9)
    t = s1 << np.uint64(17)
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = _rotl(s3, 45)
    state[0], state[1], state[2], state[3] = s0, s1, s2, s3
    return float(result >> np.uint64(11)) * (1.0 / 9007199254740992.0)


@numba.njit(cache=True)
def below(state: np.ndarray, count: int) -> int:
    """Draw a uniform integer in ``0 .. count - 1``."""
    return min(int(uniform(state) * count), count - 1)


@numba.njit(cache=True)
def pick_roulette(cumulative: np.ndarray, spin: float) -> int:
    """Find the slot a spin lands in (``roulette_select``: ``searchsorted(..., 'right')``)."""
    low, high = 0, cumulative.shape[0]
    while low < high:
        middle = (low + high) // 2
        if cumulative[middle] <= spin:
            low = middle + 1
        else:
            high = middle
    return min(low, cumulative.shape[0] - 1)


@numba.njit(cache=True)
def roulette_guide(cumulative: np.ndarray, size: int) -> np.ndarray:
    """
    Index a roulette wheel: ``guide[t]`` is the slot of the spin ``t / size`` of the total.

    A spin ``s`` lands at or after ``guide[floor(s / total * size)]``: a short scan from there
    finds the slot (:func:`pick_guided`) without a binary search's unpredictable branches.
    """
    guide = np.empty(size, dtype=np.int64)
    total = cumulative[-1]
    slot = 0
    for t in range(size):
        while slot < cumulative.shape[0] - 1 and cumulative[slot] <= t * total / size:
            slot += 1
        guide[t] = slot
    return guide


@numba.njit(cache=True)
def pick_guided(cumulative: np.ndarray, guide: np.ndarray, spin: float) -> int:
    """Find the slot of a spin as :func:`pick_roulette` does, starting from the guide."""
    size = guide.shape[0]
    t = min(int(spin / cumulative[-1] * size), size - 1)
    slot = guide[t]
    if slot > 0 and cumulative[slot - 1] > spin:
        # Rounding put the spin below the guide's start: search from the wheel's start.
        return pick_roulette(cumulative, spin)
    last = cumulative.shape[0] - 1
    while slot < last and cumulative[slot] <= spin:
        slot += 1
    return slot


@numba.njit(cache=True)
def cross_single_point(first: np.ndarray, second: np.ndarray, cut: int) -> None:
    """Swap the bits from ``cut`` on between two chromosomes, in place."""
    for b in range(cut, first.shape[0]):
        first[b], second[b] = second[b], first[b]


@numba.njit(cache=True)
def _before(v1: float, c1: float, v2: float, c2: float) -> bool:
    """Rank order: by violation, then cost, NaN costs last (``numpy.lexsort``)."""
    if v1 != v2:
        return v1 < v2
    return c1 < c2 or (not math.isnan(c1) and math.isnan(c2))


@numba.njit(cache=True)
def rank_order(cost: np.ndarray, violation: np.ndarray, order: np.ndarray) -> None:
    """Order indices best first, stably (``operators.rank_order``): a merge sort."""
    n = cost.shape[0]
    work = np.empty(n, dtype=np.int64)
    for i in range(n):
        order[i] = i
    width = 1
    while width < n:
        for low in range(0, n, 2 * width):
            middle, high = min(low + width, n), min(low + 2 * width, n)
            a, b, out = low, middle, low
            while a < middle and b < high:
                if _before(violation[order[b]], cost[order[b]], violation[order[a]],
                           cost[order[a]]):
                    work[out] = order[b]
                    b += 1
                else:
                    work[out] = order[a]
                    a += 1
                out += 1
            while a < middle:
                work[out] = order[a]
                a += 1
                out += 1
            while b < high:
                work[out] = order[b]
                b += 1
                out += 1
        order[:] = work
        width *= 2


@numba.njit(cache=True)
def decode_row(bits: np.ndarray, gene_bits: int, gray: bool, lower: np.ndarray,
               scale: np.ndarray, out: np.ndarray) -> None:
    """Decode one chromosome, ``x = Min + B (Max - Min) / (2^L - 1)`` (eq. 5)."""
    for g in range(lower.shape[0]):
        value = 0
        bit = 0
        for b in range(gene_bits):
            current = bits[g * gene_bits + b]
            bit = (bit ^ current) if gray else current
            value = (value << 1) | bit
        out[g] = lower[g] + value * scale[g]


@numba.njit(cache=True)
def mutate(state: np.ndarray, population: np.ndarray, rate: float,
           touched: np.ndarray) -> None:
    """
    Flip every bit with probability ``rate``: geometric gaps between flips, or coins.

    :param touched: set to -1 for every chromosome a bit of which was flipped, shape ``(n,)``.
    """
    size = population.size
    length = population.shape[1]
    flat = population.reshape(size)
    if rate <= 0.0 or size == 0:
        return
    if rate > 0.25:
        for b in range(size):
            if uniform(state) < rate:
                flat[b] ^= 1
                touched[b // length] = -1
        return
    scale = 1.0 / math.log1p(-rate)
    position = -1
    while True:
        gap = math.floor(math.log(1.0 - uniform(state)) * scale)
        if position + 1 + gap >= size:
            return
        position += 1 + int(gap)
        flat[position] ^= 1
        touched[position // length] = -1
