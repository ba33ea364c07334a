"""
A local refinement of the GA's best interior points, off the GA's lattice of gene values.

A gene of ``L`` bits puts an interior point on a lattice of ``(Max - Min) / (2^L - 1)`` (1 mm for
the paper's box at 12 bits), and a GA of a few dozen individuals stops near an optimum rather
than on it. A compass search (Hooke & Jeeves' pattern search without the pattern move; Kolda,
Lewis & Torczon 2003) polishes the result: every iteration scores all ``4k`` moves of one
interior-point coordinate by ``+-step`` at once (one population), takes the best move that
keeps the path feasible and lowers ``T``, and halves the step when none does. It only ever
accepts feasible, cheaper candidates, so it cannot make a plan worse; the planner checks the
result densely like any other candidate.

**Two joints.** This module is part of the paper's task-space planner for the planar two-link
arm (:mod:`trajga_ros.robot.two_link`): it assumes two joints and that arm's geometry.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.planning.model import PathModel

FloatArray = NDArray[np.float64]

#: The first step, as a fraction of the reach ``L1 + L2``.
FIRST_STEP = 1.0 / 64.0
#: The search stops once the step falls below this fraction of the reach.
LAST_STEP = 1.0 / 4096.0
#: Most iterations (each one population of ``4k`` candidates).
ITERATIONS = 30


def refine(model: PathModel, values: ArrayLike, cost: float,
           box: tuple[ArrayLike, ArrayLike] | None = None, *, iterations: int = ITERATIONS,
           deadline: float = float('inf')) -> tuple[FloatArray, float]:
    """
    Polish a feasible candidate by a compass search (the module docstring).

    :param model: the path model that scores candidates.
    :param values: the candidate's interior points, shape ``(2k,)``, feasible.
    :param cost: its ``T`` (rad).
    :param box: ``(Min, Max)`` of every coordinate (eq. 5's), which moves never leave.
    :param iterations: the most iterations.
    :param deadline: a ``time.perf_counter()`` value after which no iteration starts.
    :return: the best candidate found and its ``T``; ``values`` itself when nothing better.
    """
    best = np.asarray(values, dtype=float).copy()
    if best.size == 0:
        return best, cost
    reach = model.arm.outer_radius
    step, last = FIRST_STEP * reach, LAST_STEP * reach
    spec = model.kernel_spec() if getattr(model, 'compiled', False) else None
    if spec is not None:
        # Compiled (the same steps): some 0.2 ms in all, checked against the deadline once.
        if time.perf_counter() > deadline:
            return best, cost
        from trajga_ros.fast import polish_kernel

        lower, upper = _box_arrays(box, best.size)
        found, found_cost = polish_kernel.compass(
            start=best, cost=float(cost), lower=lower, upper=upper, clip=box is not None,
            first=step, last=last, iterations=iterations, spec=spec)
        return found, float(found_cost)
    moves = np.concatenate([np.eye(best.size), -np.eye(best.size)])
    for _ in range(iterations):
        if step < last or time.perf_counter() > deadline:
            break
        trials = best + step * moves
        if box is not None:
            trials = np.clip(trials, box[0], box[1])
        costs, violations = model.evaluate(trials)
        costs = np.where(violations == 0, costs, np.inf)
        chosen = int(np.argmin(costs))
        if costs[chosen] < cost * (1.0 - 1e-9):
            best, cost = trials[chosen], float(costs[chosen])
        else:
            step /= 2.0
    return best, cost


#: Random directions per start and iteration of :func:`polish`, besides the ``4k`` compass ones.
RANDOM_DIRECTIONS = 8
#: Step growth after an iteration that improved a start (and shrink after one that did not).
GROWTH, SHRINK = 2.0, 0.5
#: Whether :func:`polish` tries the ``4k`` compass moves besides the random ones.
COMPASS = True
#: A start whose ``T`` is this fraction above the best start's stops.
BEHIND = 0.05
#: A start whose ``T`` fell by less than this fraction in its last ``STALL_ITERATIONS``
#: iterations stops.
STALL = 5e-4
STALL_ITERATIONS = 8
#: Weight of an accepted move's direction in the shape of the random directions.
ADAPTATION = 0.3


def polish(model: PathModel, starts: ArrayLike, costs: ArrayLike,
           box: tuple[ArrayLike, ArrayLike] | None = None, *,
           rng: np.random.Generator | None = None, iterations: int = ITERATIONS,
           first_step: float = FIRST_STEP, last_step: float = LAST_STEP,
           directions: int = RANDOM_DIRECTIONS,
           deadline: float = float('inf')) -> tuple[FloatArray, FloatArray, int, int]:
    """
    Polish several feasible candidates at once: a pattern search with random directions.

    Every iteration scores, for every start still active, the ``4k`` compass moves of size
    ``step``, ``directions`` random moves of about that length (Gaussian, shaped by the moves
    the start accepted: a rank-one update by :data:`ADAPTATION`, as in CMA-ES) and,
    after a success, the pattern move (the last accepted move again, doubled) — all the starts'
    trials in **one** call of ``model.evaluate``. A start takes its best feasible trial that
    lowers ``T`` and doubles its step, or halves it; it stops once its step is below
    ``last_step`` (fractions of the reach), once its ``T`` is :data:`BEHIND` above the best
    start's (it is in another basin), or once it gained less than :data:`STALL` in
    :data:`STALL_ITERATIONS` iterations (it crawls). The random directions are what lets it slide
    along a constraint's boundary, where no compass move is both feasible and cheaper (a
    compass search stalls there; generating-set search with rotating directions, Kolda, Lewis &
    Torczon 2003, section 3.4). Only feasible, cheaper moves are accepted: a result is never
    worse than its start.

    :param model: the path model that scores candidates.
    :param starts: feasible candidates, shape ``(s, 2k)``.
    :param costs: their ``T`` (rad), shape ``(s,)``.
    :param box: ``(Min, Max)`` of every coordinate, which moves never leave.
    :param rng: random generator of the directions (default: seeded with 0).
    :param iterations: the most iterations (evaluate calls).
    :param first_step: the first step, a fraction of the reach.
    :param last_step: the last step, a fraction of the reach.
    :param directions: random directions per start and iteration.
    :param deadline: a ``time.perf_counter()`` value after which no iteration starts (the
        numpy reference only: the compiled one is bounded by ``iterations`` alone).
    :return: ``(values (s, 2k), costs (s,), candidates scored, iterations run)``.

    With a compiled model (:attr:`PathModel.compiled`) the whole search runs in one call of
    :func:`trajga_ros.fast.polish_kernel.polish`, the same steps with the same random numbers.
    """
    best = np.array(starts, dtype=float, ndmin=2)
    cost = np.array(costs, dtype=float).reshape(-1).copy()
    count, size = best.shape
    if best.size == 0:
        return best, cost, 0, 0
    rng = rng if rng is not None else np.random.default_rng(0)
    reach = model.arm.outer_radius
    normals = rng.standard_normal((iterations, count, directions, size))
    spec = model.kernel_spec() if getattr(model, 'compiled', False) else None
    if spec is not None:
        from trajga_ros.fast import polish_kernel

        lower, upper = _box_arrays(box, size)
        return polish_kernel.polish(
            starts=best, costs=cost, lower=lower, upper=upper, clip=box is not None,
            normals=normals, spec=spec, steps=polish_kernel.PolishSteps(
                first=first_step * reach, last=last_step * reach, compass=COMPASS,
                growth=GROWTH, shrink=SHRINK, adaptation=ADAPTATION, behind=BEHIND,
                stall=STALL, stall_iterations=STALL_ITERATIONS))
    step = np.full(count, first_step * reach)
    last = last_step * reach
    compass = np.concatenate([np.eye(size), -np.eye(size)]) if COMPASS else np.zeros((0, size))
    momentum = np.zeros_like(best)
    shape = np.broadcast_to(np.eye(size), (count, size, size)).copy()
    scored, done = 0, 0
    history = [cost.copy()]
    for done in range(1, iterations + 1):
        active = np.flatnonzero(step >= last)
        if len(active) == 0 or time.perf_counter() > deadline:
            done -= 1
            break
        random = np.einsum('aij,amj->ami', np.linalg.cholesky(shape[active]),
                           normals[done - 1, active])
        random /= np.sqrt(size)
        moves = np.concatenate([np.broadcast_to(compass, (len(active),) + compass.shape),
                                random], axis=1) * step[active, None, None]
        moves = np.concatenate([moves, 2.0 * momentum[active, None, :]], axis=1)
        trials = best[active, None, :] + moves                         # (a, m, 2k)
        if box is not None:
            trials = np.clip(trials, box[0], box[1])
        trial_cost, violation = model.evaluate(trials.reshape(-1, size))
        scored += trials.shape[0] * trials.shape[1]
        trial_cost = np.where(violation == 0, trial_cost, np.inf).reshape(trials.shape[:2])
        chosen = np.argmin(trial_cost, axis=1)
        lowest = trial_cost[np.arange(len(active)), chosen]
        better = lowest < cost[active] * (1.0 - 1e-9)
        winners = active[better]
        new = trials[better, chosen[better]]
        momentum[active] = 0.0
        momentum[winners] = new - best[winners]
        unit = momentum[winners] / np.linalg.norm(momentum[winners], axis=-1, keepdims=True)
        shape[winners] = (1.0 - ADAPTATION) * shape[winners] + ADAPTATION * size * (
            unit[:, :, None] * unit[:, None, :])
        shape[winners] += 1e-3 * np.eye(size)
        shape[winners] *= size / np.trace(shape[winners], axis1=1, axis2=2)[:, None, None]
        best[winners], cost[winners] = new, lowest[better]
        step[winners] *= GROWTH
        step[active[~better]] *= SHRINK
        # A start this far behind the best is in another basin, and one that gained less than
        # STALL in its last STALL_ITERATIONS iterations crawls: more steps do not pay.
        history.append(cost.copy())
        step[cost > (1.0 + BEHIND) * cost.min()] = 0.0
        if len(history) > STALL_ITERATIONS:
            step[cost > (1.0 - STALL) * history[-1 - STALL_ITERATIONS]] = 0.0
    return best, cost, scored, done


def _box_arrays(box: tuple[ArrayLike, ArrayLike] | None, size: int
                ) -> tuple[FloatArray, FloatArray]:
    """``(Min, Max)`` as float arrays of ``size`` coordinates for the kernels (zeros: none)."""
    if box is None:
        return np.zeros(size), np.zeros(size)
    return (np.broadcast_to(np.asarray(box[0], dtype=float), size).copy(),
            np.broadcast_to(np.asarray(box[1], dtype=float), size).copy())
