"""
First guesses for the GA's population, and the local polish of its best (a compass search).

``T`` counts only how far each joint turns, so a path on which every joint moves monotonically
from its start to its goal value costs exactly the straight line's ``T``, however the joints are
timed against one another. The seeds use that: besides the straight line, paths on which one
joint leads or lags the others (``q_i(s) = a_i + (b_i - a_i) s^gamma``), random such timings of
all joints, and detours that push the interior points away from the line along one joint or a
random direction (a sine bump, largest half way).

:func:`polish` is a compass (pattern) search on the genes (Kolda, Lewis & Torczon 2003): each
round considers every gene moved by ``+-step``, the point pulled toward the straight line by
a few fractions and each interior point alone pulled half way to its place on that line,
certifies (in chunks of :data:`CHUNK`, cheapest first) only those that would lower ``T``,
moves to the cheapest certified one of the first chunk that has one, and halves the step when
none is. Only certified trials are ever accepted.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
from numpy.typing import NDArray
from trajga_ros.planning.joint_space.model import HermiteJointModel

FloatArray = NDArray[np.float64]

#: Exponents ``gamma`` of the leading (< 1) and lagging (> 1) joint timings.
TIMINGS = (0.35, 2.8)
#: Sizes (rad) of the detours along one joint.
DETOURS = (0.8,)
#: Trials :func:`polish` certifies at once (the deadline is read between chunks).
CHUNK = 8
#: Fractions of the way to the straight line that :func:`polish` tries each round.
PULLS = (0.25, 0.5, 1.0)


def timed(model: HermiteJointModel, gammas: FloatArray) -> FloatArray:
    """Genes ``(p, k * n)`` of the monotone timings ``s^gamma`` per joint, ``gammas (p, n)``."""
    s = np.arange(1, model.k + 1) / (model.k + 1)
    progress = s[None, :, None] ** np.asarray(gammas, dtype=float)[:, None, :]
    points = model.start + progress * (model.goal - model.start)
    return points.reshape(len(gammas), -1)


def initial_seeds(model: HermiteJointModel, rng: np.random.Generator,
                  random_count: int = 4) -> FloatArray:
    """
    Build the seeds ``(s, k * n)``, most promising first (module docstring).

    The straight line, each joint leading then lagging, the detours along each joint, then
    ``random_count`` random timings and as many random detours.

    Every seed lies in the search box (clipped to it).
    """
    n, k = model.n, model.k
    leads, lags = np.ones((n, n)), np.ones((n, n))
    np.fill_diagonal(leads, TIMINGS[0])
    np.fill_diagonal(lags, TIMINGS[1])
    bump = np.sin(np.pi * np.arange(1, k + 1) / (k + 1))[:, None]
    straight = model.straight.reshape(k, n)
    detours = [straight + sign * size * bump * np.eye(n)[joint]
               for size in DETOURS for joint in range(n) for sign in (1.0, -1.0)]
    directions = rng.normal(size=(random_count, n))
    directions *= 0.8 / np.linalg.norm(directions, axis=1, keepdims=True)
    seeds = [timed(model, np.concatenate([np.ones((1, n)), leads, lags])),
             np.array(detours).reshape(len(detours), -1),
             timed(model, np.exp(rng.uniform(-1.3, 1.3, size=(random_count, n)))),
             np.array([straight + bump * d for d in directions]).reshape(random_count, -1)]
    return np.clip(np.concatenate(seeds), model.lower, model.upper)


def polish(model: HermiteJointModel, values: FloatArray, cost: float, deadline: float,
           step: float = 0.2, min_step: float = 0.01, rounds: int = 40,
           clock: Callable[[], float] = time.perf_counter,
           good_enough: float = 1.0 + 1e-4) -> tuple[FloatArray, float]:
    """
    Lower the ``T`` of a certified candidate by a compass search (module docstring).

    :param values: genes ``(k * n,)`` of a feasible candidate.
    :param cost: its ``T`` (rad).
    :param deadline: ``clock()`` value (s) by which the search ends: no round or chunk starts
        that would end after it, were it as long as the last one.
    :param step: first step (rad) of every gene.
    :param min_step: the search ends when the step falls below this (rad).
    :param good_enough: the search ends when ``T`` is at most this factor of the straight
        line's.
    :return: the best genes and their ``T``; the input when nothing better was certified.
    """
    x = np.asarray(values, dtype=float).copy()
    genes = len(x)
    eye = np.eye(genes)
    knot_masks = np.repeat(np.eye(model.k), model.n, axis=1)
    straight = model.straight
    floor = model.lower_bound
    round_time = chunk_time = 0.0
    for _ in range(rounds):
        began = clock()
        if step < min_step or began + round_time > deadline or cost <= floor * good_enough:
            break
        pulls = x + np.array(PULLS)[:, None] * (straight - x)
        # Each interior point alone pulled half way to its place on the straight line.
        knots = x + 0.5 * (knot_masks * (straight - x))
        trials = np.clip(np.concatenate([pulls, knots, x + step * eye, x - step * eye]),
                         model.lower, model.upper)
        # T needs no certificate: only trials that would lower it are checked, cheapest first,
        # a chunk at a time; the first chunk with a certified one moves the search.
        costs = model.problem.cost(model.sample(trials))
        order = np.argsort(costs, kind='stable')
        order = order[costs[order] < cost - 1e-12]
        moved = False
        for first in range(0, len(order), CHUNK):
            chunk_began = clock()
            if chunk_began + chunk_time > deadline:
                break
            chunk = order[first:first + CHUNK]
            _, violations = model.score(trials[chunk])
            chunk_time = clock() - chunk_began
            ok = np.flatnonzero(violations == 0)
            if len(ok):
                best = chunk[ok[0]]
                x, cost, moved = trials[best].copy(), float(costs[best]), True
                break
        if not moved:
            step *= 0.5
        round_time = clock() - began
    return x, cost
