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
