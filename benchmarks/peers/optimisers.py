"""
General optimisers over trajga's interior-point parameterisation: scipy's DE and CMA-ES.

Both search the interior points of the Hermite path (the ``default`` preset's polar one), scored
a whole population at a time by trajga's own :class:`trajga_ros.planning.PathModel`, with
:data:`benchmarks.peers.common.PENALTY` per constraint violation, and their best candidates
go through the same final dense check as trajga's.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from numpy.typing import NDArray
from trajga_ros.planning import PathModel

from benchmarks.model import Task
from benchmarks.peers.common import Attempt, finish_optimiser, penalised, search_box

FloatArray = NDArray[np.float64]


def run_differential_evolution(task: Task, seed: int, path_space: str = 'polar',
                               max_time: float = 5.0) -> list[Attempt]:
    """
    Run scipy's DE (best1bin, population 15 x dimensions, tol 0.01), whole populations a call.

    :param path_space: the Hermite curve's coordinates, as the ``default`` preset's (polar).
    :param max_time: wall-time budget (s), like the ``default`` preset's.
    """
    from scipy.optimize import differential_evolution

    started = time.perf_counter()
    model = PathModel(task.problem, task.q_start, path_space)
    lower, upper = search_box(task)
    evaluations = [0]

    def fitness(x: FloatArray) -> FloatArray:
        # vectorized=True hands over the population as columns: shape (dimensions, size).
        evaluations[0] += x.shape[1]
        return penalised(*model.evaluate(x.T))

    def out_of_time(intermediate_result: Any) -> None:
        # scipy passes an OptimizeResult to a callback whose parameter has this name.
        if time.perf_counter() - started > max_time:
            raise StopIteration

    result = differential_evolution(fitness, list(zip(lower, upper)), maxiter=300, popsize=15,
                                    tol=0.01, polish=False, vectorized=True,
                                    updating='deferred', rng=np.random.default_rng(seed),
                                    callback=out_of_time)
    return finish_optimiser('DE (scipy)', model, result.population,
                             result.population_energies, started,
                             {'evaluations': evaluations[0], 'generations': int(result.nit)})


def cma_available() -> bool:
    """Tell whether the ``cma`` package imports."""
    try:
        import cma  # noqa: F401
    except ImportError:
        return False
    return True


def run_cma_es(task: Task, seed: int, path_space: str = 'polar', max_time: float = 5.0,
               max_evaluations: int = 4000, population: int = 24) -> list[Attempt]:
    """
    CMA-ES (``cma``) in the unit box of the interior points, a whole population per call.

    The start is a uniform random point (from ``seed``) with step size 0.3 of the box; the
    default population (8 or 9 here) gets stuck on the penalty's plateaus, 24 does not.
    """
    import cma

    started = time.perf_counter()
    model = PathModel(task.problem, task.q_start, path_space)
    lower, upper = search_box(task)
    rng = np.random.default_rng(seed)
    strategy = cma.CMAEvolutionStrategy(
        rng.uniform(0.0, 1.0, lower.size), 0.3,
        {'bounds': [0.0, 1.0], 'seed': seed + 1, 'verbose': -9, 'popsize': population,
         'maxfevals': max_evaluations, 'timeout': max_time, 'tolfun': 1e-6})
    best_values, best_fitness = [], []
    evaluations = 0
    while not strategy.stop():
        unit = np.array(strategy.ask())
        values = lower + unit * (upper - lower)
        scores = penalised(*model.evaluate(values))
        strategy.tell(list(unit), scores.tolist())
        evaluations += len(unit)
        keep = np.argsort(scores)[:2]
        best_values.extend(values[keep])
        best_fitness.extend(scores[keep])
    return finish_optimiser('CMA-ES (cma)', model, np.array(best_values),
                             np.array(best_fitness), started,
                             {'evaluations': evaluations, 'generations': strategy.countiter})
