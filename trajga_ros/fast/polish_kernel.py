"""
The memetic polish compiled: :func:`trajga_ros.planning.refine.polish` in one call (numba).

The numpy :func:`~trajga_ros.planning.refine.polish` is the reference; this is the same pattern
search, step for step, with the model's compiled scoring
(:func:`trajga_ros.fast.population.evaluate_population`) called from inside the loop, so that
an iteration costs its evaluations and nothing else (in numpy, some 40 small array operations
per iteration, about 0.1 ms, cost more than the evaluations). The random directions are drawn
by the caller (the same ``numpy`` stream as the reference); only the Cholesky factor of each
start's direction shape is computed here (a few lines for ``2k <= 16`` coordinates).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numba
import numpy as np
from trajga_ros.fast.interface import check_array, ScoreSpec
from trajga_ros.fast.paths import L1, L2
from trajga_ros.fast.population import trace, unsafe


@numba.njit(cache=True)
def _cholesky(matrix: np.ndarray) -> np.ndarray:
    """Lower Cholesky factor of a small symmetric positive definite matrix."""
    n = matrix.shape[0]
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(i + 1):
            total = matrix[i, j]
            for k in range(j):
                total -= out[i, k] * out[j, k]
            if i == j:
                out[i, i] = math.sqrt(max(total, 1e-300))
            else:
                out[i, j] = total / out[j, j]
    return out


@numba.njit(cache=True)
def _cheapest_safe(row: int, moves: int, below: float, trial_cost: np.ndarray,
                   invalid: np.ndarray, q1: np.ndarray, q2: np.ndarray, trig: np.ndarray,
                   fspec: np.ndarray, ispec: np.ndarray, obstacles: np.ndarray,
                   radii: np.ndarray, lengths: np.ndarray, order: np.ndarray,
                   safe: np.ndarray) -> int:
    """
    Find the cheapest feasible trial of one start costing less than ``below`` (-1: none).

    The trials ``row .. row + moves - 1`` are traced (cost, validity, joint path) already;
    the continuous check runs on them in order of cost (a stable insertion sort: equal costs
    keep their order, as the reference's ``argmin``) until one passes: the same choice as
    checking them all, at the price of the few cheapest.
    """
    count = 0
    for m in range(moves):
        r = row + m
        value = trial_cost[r]
        if invalid[r] != 0.0 or not value < below:
            continue
        j = count
        while j > 0 and trial_cost[order[j - 1]] > value:
            order[j] = order[j - 1]
            j -= 1
        order[j] = r
        count += 1
    for j in range(count):
        r = order[j]
        if unsafe(q1[r], q2[r], trig[r], fspec, ispec, obstacles, radii, lengths, safe) == 0.0:
            return r
    return -1


@numba.njit(cache=True)
def _polish(best: np.ndarray, cost: np.ndarray, lower: np.ndarray, upper: np.ndarray,
           clip: bool, first: float, last: float, normals: np.ndarray, compass: bool,
           growth: float, shrink: float, adaptation: float, behind: float, stall: float,
           stall_iterations: int, weights: np.ndarray, end_weights: np.ndarray,
           fspec: np.ndarray, ispec: np.ndarray, obstacles: np.ndarray, radii: np.ndarray
           ) -> tuple[np.ndarray, np.ndarray, int, int]:
    """
    Run the pattern search of :func:`trajga_ros.planning.refine.polish` (see there), compiled.

    :param best: the starts, shape ``(s, 2k)``, feasible; ``cost`` their ``T``; both copied.
    :param normals: the random directions, shape ``(iterations, s, directions, 2k)``.
    :param first: the first step (m); ``last`` the last (m).
    :return: ``(values, costs, candidates scored, iterations run)``.
    """
    best = best.copy()
    cost = cost.copy()
    count, size = best.shape
    iterations, directions = normals.shape[0], normals.shape[2]
    moves = (2 * size if compass else 0) + directions + 1
    step = np.full(count, first)
    momentum = np.zeros((count, size))
    shape = np.zeros((count, size, size))
    for s in range(count):
        for i in range(size):
            shape[s, i, i] = 1.0
    history = np.empty((iterations + 1, count))
    history[0] = cost
    scored, done = 0, 0
    rows, samples = count * moves, weights.shape[0]
    trials = np.empty((rows, size))
    owner = np.empty(rows, dtype=np.int64)
    trial_cost, invalid = np.empty(rows), np.empty(rows)
    q1, q2, trig = np.empty((rows, samples)), np.empty((rows, samples)), \
        np.empty((rows, 4, samples))
    kx, ky = np.empty(size // 2 + 2), np.empty(size // 2 + 2)
    first, second = np.empty(samples), np.empty(samples)
    valid = np.empty(samples, dtype=np.bool_)
    safe = np.empty(samples - 1, dtype=np.bool_)
    order = np.empty(moves, dtype=np.int64)
    lengths = np.array([fspec[L1], fspec[L2]])
    for iteration in range(iterations):
        active = np.flatnonzero(step >= last)
        if len(active) == 0:
            break
        done = iteration + 1
        row = 0
        for s in active:
            factor = _cholesky(shape[s])
            for m in range(moves):
                move = np.zeros(size)
                if compass and m < 2 * size:
                    move[m % size] = step[s] if m < size else -step[s]
                elif m < moves - 1:
                    z = normals[iteration, s, m - (2 * size if compass else 0)]
                    for i in range(size):
                        total = 0.0
                        for j in range(i + 1):
                            total += factor[i, j] * z[j]
                        move[i] = total * step[s] / math.sqrt(size)
                else:
                    move[:] = 2.0 * momentum[s]
                for i in range(size):
                    value = best[s, i] + move[i]
                    if clip:
                        value = min(max(value, lower[i]), upper[i])
                    trials[row, i] = value
                owner[row] = s
                row += 1
        for r in range(row):
            trial_cost[r], invalid[r] = trace(trials[r], weights, end_weights, fspec, ispec,
                                              kx, ky, first, second, q1[r], q2[r], valid,
                                              trig[r])
        scored += row
        row = 0
        for s in active:
            chosen = _cheapest_safe(row, moves, cost[s] * (1.0 - 1e-9), trial_cost, invalid,
                                    q1, q2, trig, fspec, ispec, obstacles, radii, lengths,
                                    order, safe)
            lowest = trial_cost[chosen] if chosen >= 0 else np.inf
            momentum[s] = 0.0
            if chosen >= 0:
                new = trials[chosen].copy()
                momentum[s] = new - best[s]
                unit = momentum[s] / math.sqrt(np.sum(momentum[s] ** 2))
                shape[s] = (1.0 - adaptation) * shape[s] + adaptation * size * np.outer(unit,
                                                                                        unit)
                for i in range(size):
                    shape[s, i, i] += 1e-3
                shape[s] *= size / np.trace(shape[s])
                best[s], cost[s] = new, lowest
                step[s] *= growth
            else:
                step[s] *= shrink
            row += moves
        history[done] = cost
        lowest_cost = cost.min()
        for s in range(count):
            if cost[s] > (1.0 + behind) * lowest_cost:
                step[s] = 0.0
            if done >= stall_iterations and \
                    cost[s] > (1.0 - stall) * history[done - stall_iterations, s]:
                step[s] = 0.0
    return best, cost, scored, done


@numba.njit(cache=True, nogil=True)
def _compass(best: np.ndarray, cost: float, lower: np.ndarray, upper: np.ndarray, clip: bool,
            first: float, last: float, iterations: int, weights: np.ndarray,
            end_weights: np.ndarray, fspec: np.ndarray, ispec: np.ndarray,
            obstacles: np.ndarray, radii: np.ndarray) -> tuple[np.ndarray, float]:
    """
    Run the compass search of :func:`trajga_ros.planning.refine.refine` (see there), compiled.

    Every iteration traces the ``4k`` moves ``best +- step e_i`` and certifies them in order
    of ``T`` until one passes (:func:`_cheapest_safe`): the reference's choice.

    :param best: the candidate, shape ``(2k,)``, feasible; ``cost`` its ``T``; copied.
    :param first: the first step (m); ``last`` the last (m).
    :return: ``(values, cost)``.
    """
    best = best.copy()
    size = best.shape[0]
    moves, samples = 2 * size, weights.shape[0]
    trials = np.empty((moves, size))
    trial_cost, invalid = np.empty(moves), np.empty(moves)
    q1, q2 = np.empty((moves, samples)), np.empty((moves, samples))
    trig = np.empty((moves, 4, samples))
    kx, ky = np.empty(size // 2 + 2), np.empty(size // 2 + 2)
    first_axis, second_axis = np.empty(samples), np.empty(samples)
    valid = np.empty(samples, dtype=np.bool_)
    safe = np.empty(samples - 1, dtype=np.bool_)
    order = np.empty(moves, dtype=np.int64)
    lengths = np.array([fspec[L1], fspec[L2]])
    step = first
    for _ in range(iterations):
        if step < last:
            break
        for m in range(moves):
            for i in range(size):
                unit = 0.0
                if i == m % size:
                    unit = 1.0 if m < size else -1.0
                value = best[i] + step * unit
                if clip:
                    value = min(max(value, lower[i]), upper[i])
                trials[m, i] = value
            trial_cost[m], invalid[m] = trace(trials[m], weights, end_weights, fspec, ispec,
                                              kx, ky, first_axis, second_axis, q1[m], q2[m],
                                              valid, trig[m])
        chosen = _cheapest_safe(0, moves, cost * (1.0 - 1e-9), trial_cost, invalid, q1, q2,
                                trig, fspec, ispec, obstacles, radii, lengths, order, safe)
        if chosen >= 0:
            best[:] = trials[chosen]
            cost = trial_cost[chosen]
        else:
            step /= 2.0
    return best, cost


class PolishSteps(NamedTuple):
    """
    The settings of the pattern search (:func:`trajga_ros.planning.refine.polish`'s constants).

    :ivar first: the first step (m); ``last`` the step (m) below which a start is done.
    :ivar compass: whether the ``4k`` compass moves are tried besides the random directions.
    :ivar growth: the step's factor after a success; ``shrink`` after a failure.
    :ivar adaptation: how fast the search's shape follows the successful moves.
    :ivar behind: the weight of the momentum move.
    :ivar stall: the relative improvement under which an iteration counts as stalled;
        ``stall_iterations`` stalled iterations end the search.
    """

    first: float
    last: float
    compass: bool
    growth: float
    shrink: float
    adaptation: float
    behind: float
    stall: float
    stall_iterations: int


def _box(lower: np.ndarray, upper: np.ndarray, size: int) -> None:
    check_array('lower', lower, np.float64, 1, (size,))
    check_array('upper', upper, np.float64, 1, (size,))


def polish(*, starts: np.ndarray, costs: np.ndarray, lower: np.ndarray, upper: np.ndarray,
           clip: bool, normals: np.ndarray, steps: PolishSteps, spec: ScoreSpec
           ) -> tuple[np.ndarray, np.ndarray, int, int]:
    """
    Run the pattern search of :func:`trajga_ros.planning.refine.polish`, compiled (checked).

    :param starts: feasible candidates, shape ``(s, 2k)`` (m); ``costs`` their ``T`` (rad).
    :param lower: ``Min`` of every coordinate (m), ``upper`` its ``Max``: the moves are clipped
        into them when ``clip``.
    :param normals: the random directions, shape ``(iterations, s, directions, 2k)``.
    :param steps: the search's settings; ``spec`` the model it scores with.
    :return: ``(values, costs, candidates scored, iterations run)``.
    :raises trajga_ros.fast.interface.KernelArgumentError: on an array of another type.
    """
    count, size = check_array('starts', starts, np.float64, 2).shape
    check_array('costs', costs, np.float64, 1, (count,))
    _box(lower, upper, size)
    check_array('normals', normals, np.float64, 4, (None, count, None, size))
    if not isinstance(spec, ScoreSpec):
        raise TypeError('spec must be a ScoreSpec')
    return _polish(starts, costs, lower, upper, bool(clip), float(steps.first),
                   float(steps.last), normals, bool(steps.compass), float(steps.growth),
                   float(steps.shrink), float(steps.adaptation), float(steps.behind),
                   float(steps.stall), int(steps.stall_iterations), *spec)


def compass(*, start: np.ndarray, cost: float, lower: np.ndarray, upper: np.ndarray,
            clip: bool, first: float, last: float, iterations: int, spec: ScoreSpec
            ) -> tuple[np.ndarray, float]:
    """
    Run the compass search of :func:`trajga_ros.planning.refine.refine`, compiled (checked).

    :param start: a feasible candidate, shape ``(2k,)`` (m); ``cost`` its ``T`` (rad).
    :param lower: as :func:`polish`'s; ``first``, ``last``: the first and last step (m).
    :param iterations: the most iterations.
    :return: ``(values, cost)``.
    :raises trajga_ros.fast.interface.KernelArgumentError: on an array of another type.
    """
    size = check_array('start', start, np.float64, 1).shape[0]
    _box(lower, upper, size)
    if not isinstance(spec, ScoreSpec):
        raise TypeError('spec must be a ScoreSpec')
    return _compass(start, float(cost), lower, upper, bool(clip), float(first), float(last),
                    int(iterations), *spec)
