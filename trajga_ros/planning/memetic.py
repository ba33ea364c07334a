"""
The memetic search's pieces (the ``default`` preset): seeds, when the grid pays, the polish.

:mod:`trajga_ros.planning.attempt` runs the pipeline; this module holds what makes it memetic:

- :func:`seed_pool`: the GA's first population seeded with the best detours of the straight
  joint motion (:func:`trajga_ros.planning.joint_paths.detours`), all scored in one call;
- :func:`smooth_model_is_weak`: where the coarse joint-space grid pays before the GA (else it
  runs only when the GA finds nothing);
- :func:`polish_best`: the GA's best few distinct feasible candidates polished together by a
  pattern search with adapted random directions (:func:`trajga_ros.planning.refine.polish`).

**Two joints.** This module is part of the paper's task-space planner for the planar two-link
arm (:mod:`trajga_ros.robot.two_link`): it assumes two joints and that arm's geometry.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from trajga_ros.planning import joint_paths
from trajga_ros.planning.model import CERTIFIED_STEPS, PathModel
from trajga_ros.planning.refine import polish

FloatArray = NDArray[np.float64]

#: Detours of the straight joint motion seeded into the GA's first population.
SEEDS = 12
#: Distinct feasible candidates polished (:func:`trajga_ros.planning.refine.polish`),
#: its most iterations (calls of the model), random directions per start and iteration, and
#: first step (a fraction of the reach).
POLISH_STARTS = 2
POLISH_ITERATIONS = 50
POLISH_DIRECTIONS = 8
POLISH_FIRST_STEP = 1.0 / 64.0
#: Ends this close to a joint limit (rad), or with ``|sin theta2|`` below this, make
#: the coarse grid run first (:func:`smooth_model_is_weak`).
WEAK_END_LIMIT = math.radians(1.0)
WEAK_END_SINE = 0.25
#: Above this many interior points the planner runs a GA of this many first
#: (:data:`trajga_ros.planning.attempt.STAGED_POINTS` is this): the smooth model alone is weaker
#: there.
STAGED_POINTS = 3


def smooth_model_is_weak(model: PathModel, q_start: FloatArray, q_target: FloatArray) -> bool:
    """
    Tell whether the coarse grid pays before the GA even in a memetic search.

    Where the smooth model is known to follow the free space poorly, the grid's path is the
    better seed and yardstick (issue 12's families): few steps (fewer than
    :data:`trajga_ros.planning.model.CERTIFIED_STEPS`: long intervals), fewer than 2 or more
    than :data:`STAGED_POINTS` interior points, a large clearance (the links' ends rounded:
    narrow passages), an end near the edge of the reach (``|sin theta2|`` below
    :data:`WEAK_END_SINE`) or within :data:`WEAK_END_LIMIT` of a joint limit (the curve must
    leave it along the limit).
    """
    problem = model.problem
    ends = np.stack([q_start, q_target])
    limits = problem.arm.joint_limits
    on_limit = np.any(np.abs(ends[:, :, None] - limits[None, :, :]) < WEAK_END_LIMIT)
    return bool(problem.steps < CERTIFIED_STEPS or model.rounds_ends or on_limit
                or not 2 <= problem.interior_points <= STAGED_POINTS
                or np.any(np.abs(np.sin(ends[:, 1])) < WEAK_END_SINE))


def seed_pool(model: PathModel, paths: list[FloatArray],
              detours: FloatArray | None = None) -> list[FloatArray]:
    """
    Make the GA's seeds: every path's interior points (:meth:`PathModel.values_along`).

    :param detours: polylines of equal vertex counts, shape ``(d, n, 2)``, all scored in one
        call: the best :data:`SEEDS` (feasible first, by ``T``; then by violation) are added.
    """
    values = [model.values_along(path) for path in paths]
    if detours is None or model.problem.interior_points == 0:
        return values
    pool = joint_paths.points_along(model.problem, detours)
    cost, violation = model.evaluate(pool)
    return values + list(pool[np.lexsort((cost, violation))[:SEEDS]])


def polish_best(model: PathModel, candidates: FloatArray, costs: FloatArray,
                box: tuple[FloatArray, FloatArray] | None, seed: int | None) -> FloatArray:
    """
    Polish the best :data:`POLISH_STARTS` feasible candidates together (one call per step).

    :param candidates: feasible candidates, best first, shape ``(c, 2k)``; ``costs`` their T.
    :param seed: seed of the random directions.
    :return: the polished candidates, cheapest first.
    """
    polished, cost, _, _ = polish(model, candidates[:POLISH_STARTS], costs[:POLISH_STARTS], box,
                                  rng=np.random.default_rng(seed), iterations=POLISH_ITERATIONS,
                                  directions=POLISH_DIRECTIONS, first_step=POLISH_FIRST_STEP)
    return polished[np.argsort(cost, kind='stable')]
