"""
What the peers of the comparison share: their :class:`Attempt`, the penalty, the final check.

The scalar optimisers score with :data:`PENALTY` per violation, and every optimiser's path
must pass the planner's final dense check (:func:`dense_feasible`).

Every planner sees the same collision model (:mod:`benchmarks.model`); the caller computes the
cost, the verdict of the independent checker and the execution time of what it claims.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray
from trajga_ros.planning import first_dense_feasible, PathModel

from benchmarks.model import Task

FloatArray = NDArray[np.float64]

#: Added per constraint violation to the cost seen by the scalar optimisers: larger than any
#: cost, so that every feasible candidate beats every infeasible one, and infeasible ones are
#: ordered by violation, then cost, as the GA's ranking does (feasible first, by cost).
PENALTY = 1e4
#: Cost (rad) standing for a path with unreachable samples (NaN cost).
NAN_COST = 1e3


@dataclass
class Attempt:
    """
    What one planner returned for one scene and seed (at one time budget).

    :ivar planner: the planner's label in the report.
    :ivar claimed: True when the planner says it found a valid path.
    :ivar q_path: that path (rad), shape ``(n, 2)``; None when none is claimed.
    :ivar plan_time_s: wall time (s) of the search and the planner's own final checks.
    :ivar smooth: True when the path is a dense sampling of a smooth curve (time-parameterised
        time-optimally along a spline), False for a polyline with corners (stops at each corner).
    :ivar duration_s: execution time when the planner computed it itself (trajga), else None.
    :ivar note: outcome or remark.
    :ivar extra: planner-specific counters (evaluations, generations...).
    """

    planner: str
    claimed: bool
    q_path: FloatArray | None
    plan_time_s: float
    smooth: bool
    duration_s: float | None = None
    note: str = ''
    extra: dict[str, Any] = field(default_factory=dict)


def search_box(task: Task) -> tuple[FloatArray, FloatArray]:
    """Bounds of the interior-point coordinates: the GA's (eq. 5's Min and Max)."""
    problem = task.problem
    bounds = problem.search_bounds if problem.search_bounds is not None \
        else problem.arm.workspace_bounds()
    k = problem.interior_points
    return np.tile(bounds[:, 0], k), np.tile(bounds[:, 1], k)


def penalised(cost: FloatArray, violation: FloatArray) -> FloatArray:
    """Scalar fitness with the GA's order: feasible by cost, then by violation and cost."""
    cost = np.where(np.isfinite(cost), cost, NAN_COST)
    return cost + PENALTY * violation


def dense_feasible(model: PathModel, candidates: FloatArray) -> FloatArray | None:
    """
    Return the joint path of the first candidate that passes the planner's final check.

    :func:`trajga_ros.planning.first_dense_feasible`, what :func:`trajga_ros.planning.plan`
    does after the GA, so every optimiser's path is held to the same standard.
    """
    chosen = first_dense_feasible(model, candidates)
    return None if chosen is None else chosen[2]


def finish_optimiser(label: str, model: PathModel, values: FloatArray, fitness: FloatArray,
                     started: float, extra: dict[str, Any]) -> list[Attempt]:
    """Keep the feasible candidates, best first, and report the first dense-feasible one."""
    order = np.argsort(fitness)
    feasible = order[fitness[order] < PENALTY]
    q = dense_feasible(model, values[feasible[:8]])
    elapsed = time.perf_counter() - started
    note = 'feasible' if q is not None else ('no feasible candidate' if len(feasible) == 0
                                             else 'no candidate passed the dense check')
    return [Attempt(label, q is not None, q, elapsed, True, note=note, extra=extra)]
