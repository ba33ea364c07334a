"""
First guesses for the task-space GA, and the compass polish of its best candidate.

Seeds (:func:`initial_seeds`) are joint paths mapped into the task space: the interior knots
of a seed sit at the tips and redundant angles of configurations along a joint path from the
start to a goal configuration, so that the tip's Hermite path follows that joint path's tip.
The joint paths are the straight line, each joint leading or lagging the others
(``q_i(s) = a_i + (b_i - a_i) s^gamma``, monotone, so with the straight line's ``T``), and
detours (a sine bump along one joint or a random direction, largest half way); for a position
goal the goal configurations are the inverse kinematics of the goal tip with the free joints
at and near the start's. Then the straight line of the tip with the free joints interpolated,
and random genes.

:func:`polish` is a compass (pattern) search on the genes (Kolda, Lewis & Torczon 2003): each
round every gene is moved by ``+-step`` (a share of its range), ``T`` of every trial is
computed without a certificate, only trials that would lower it are certified (cheapest first,
a chunk at a time) and the first certified one is taken; the step halves when none is. Only
certified trials are ever accepted. It ends when the step is below :data:`MIN_SHARE` of the
ranges or when :data:`STALL_ROUNDS` rounds gained less than :data:`STALL_GAIN` of ``T``.
"""

from __future__ import annotations

import time
from typing import Callable

import numpy as np
from numpy.typing import NDArray
from trajga_ros.planning.task_space_chain.geometry import wrap
from trajga_ros.planning.task_space_chain.model import TaskSpaceModel

FloatArray = NDArray[np.float64]

#: Exponents ``gamma`` of the leading (< 1) and lagging (> 1) joint timings.
TIMINGS = (0.35, 2.8)
#: Size (rad) of the detours along one joint.
DETOUR = 0.8
#: Free joints' angles (rad, added to the start's) of the goal configurations of a position goal.
GOAL_TURNS = (0.0, 0.6, -0.6, 1.2, -1.2)
#: Trials :func:`polish` certifies at once (the deadline is read between chunks).
CHUNK = 8
#: First step of :func:`polish` as a share of each gene's range.
FIRST_STEP = 0.02
#: :func:`polish` ends when its step falls below this share of each gene's range.
MIN_SHARE = 1.0 / 1024
#: :func:`polish` ends when this many rounds together gained less than :data:`STALL_GAIN`.
STALL_ROUNDS = 6
#: Relative gain of ``T`` (see :data:`STALL_ROUNDS`).
STALL_GAIN = 5e-4


def goal_configurations(model: TaskSpaceModel) -> list[FloatArray]:
    """
    Goal configurations to aim the seeds at (rad): the joint goal, or a position goal's.

    For a position goal: the inverse kinematics of the goal tip on the model's pair and branch
    with the start's free joints turned by :data:`GOAL_TURNS` (within their limits), each the
    representative nearest the start, those within reach and the joint limits.
    """
    if model.goal_q is not None:
        return [model.goal_q]
    found = []
    for turn in GOAL_TURNS:
        limits = model.limits
        free = np.clip(model.start_angles + turn, model.free_low, model.free_high)
        q, out = model.solve(model.goal_tip, free)
        q = model.start + wrap(q - model.start)
        if out == 0 and np.all((q >= limits[:, 0]) & (q <= limits[:, 1])):
            found.append(q)
    return found


def initial_seeds(model: TaskSpaceModel, rng: np.random.Generator,
                  random_count: int = 6) -> FloatArray:
    """Build the seeds ``(s, genes)``, most promising first (module docstring), in the box."""
    n, k = model.n, model.k
    s = (np.arange(1, k + 1) / (k + 1))[:, None]
    bump = np.sin(np.pi * s)
    seeds = []
    for goal in goal_configurations(model):
        delta = goal - model.start
        gammas = [np.ones(n)] + [np.where(np.arange(n) == j, g, 1.0)
                                 for g in TIMINGS for j in range(n)]
        for gamma in gammas:
            seeds.append(model.genes_of(model.start + s ** gamma * delta, goal))
        straight = model.start + s * delta
        for joint in range(n):
            for sign in (1.0, -1.0):
                seeds.append(model.genes_of(straight + sign * DETOUR * bump * np.eye(n)[joint],
                                            goal))
        directions = rng.normal(size=(random_count, n))
        directions *= DETOUR / np.linalg.norm(directions, axis=1, keepdims=True)
        seeds += [model.genes_of(straight + bump * d, goal) for d in directions]
    tips = model.start_tip + s * (model.goal_tip - model.start_tip)
    end_angles = model.start_angles if model.goal_angles is None else model.goal_angles
    angles = model.start_angles + s * (end_angles - model.start_angles)
    tail = np.zeros(0) if model.goal_q is not None else model.start_angles
    seeds.append(np.concatenate([np.hstack([tips, angles]).reshape(-1), tail]))
    seeds += list(model.lower + rng.random((random_count, model.genes))
                  * (model.upper - model.lower))
    return np.clip(np.array(seeds), model.lower, model.upper)


def polish(model: TaskSpaceModel, values: FloatArray, cost: float, deadline: float,
           min_share: float = MIN_SHARE, rounds: int = 60,
           clock: Callable[[], float] = time.perf_counter) -> tuple[FloatArray, float]:
    """
    Lower the ``T`` of a certified candidate by a compass search (module docstring).

    :param values: genes ``(genes,)`` of a feasible candidate.
    :param cost: its ``T`` (rad).
    :param deadline: ``clock()`` value (s) by which the search ends: no round or chunk starts
        that would end after it, were it as long as the last one.
    :param min_share: the search ends when the step falls below this share of the ranges.
    :param rounds: at most this many rounds; it also ends when :data:`STALL_ROUNDS` rounds
        together lowered ``T`` by less than :data:`STALL_GAIN`.
    :return: the best genes and their ``T``; the input when nothing better was certified.
    """
    x = np.asarray(values, dtype=float).copy()
    span = model.upper - model.lower
    share = FIRST_STEP
    eye = np.eye(model.genes)
    floor = model.lower_bound
    round_time = chunk_time = 0.0
    history = [cost]
    for _ in range(rounds):
        began = clock()
        stalled = len(history) > STALL_ROUNDS \
            and history[-1 - STALL_ROUNDS] - cost < STALL_GAIN * cost
        if share < min_share or began + round_time > deadline or cost <= floor * (1 + 1e-4) \
                or stalled:
            break
        step = share * span
        trials = np.clip(np.concatenate([x + step * eye, x - step * eye]), model.lower,
                         model.upper)
        costs, excess = model.costs(trials)
        order = np.argsort(costs, kind='stable')
        order = order[(costs[order] < cost - 1e-12) & (excess[order] == 0)]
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
            share *= 0.5
        history.append(cost)
        round_time = clock() - began
    return x, cost
