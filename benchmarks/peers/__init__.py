"""
The planners trajga is compared with, behind one interface: ``run(task, seed) -> [Attempt]``.

- trajga itself (:mod:`benchmarks.peers.trajga`, presets ``paper`` and ``default``);
- OMPL in the 2-D joint space: RRTConnect with simplification, and RRT* read at several time
  budgets (:mod:`benchmarks.peers.ompl_planners`);
- scipy's ``differential_evolution`` and CMA-ES (``cma``) over trajga's interior-point
  parameterisation (:mod:`benchmarks.peers.optimisers`);
- a plain GA written with DEAP, one individual at a time (:mod:`benchmarks.peers.deap_ga`).

What they share (the :class:`Attempt`, the penalty, the final dense check) is
:mod:`benchmarks.peers.common`. ``ompl``, ``cma`` and ``deap`` are the optional ``bench``
extra: each module imports its package only when it runs.
"""

from benchmarks.peers.common import Attempt, dense_feasible, penalised, PENALTY
from benchmarks.peers.deap_ga import deap_available, run_deap_ga
from benchmarks.peers.ompl_planners import ompl_available, run_rrt_connect, run_rrt_star
from benchmarks.peers.optimisers import cma_available, run_cma_es, run_differential_evolution
from benchmarks.peers.trajga import run_trajga

__all__ = ['Attempt', 'cma_available', 'deap_available', 'dense_feasible', 'ompl_available',
           'PENALTY', 'penalised', 'run_cma_es', 'run_deap_ga', 'run_differential_evolution',
           'run_rrt_connect', 'run_rrt_star', 'run_trajga']
