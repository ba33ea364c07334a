"""
Comparison benchmark of trajga against OMPL, a C-space grid optimum and general optimisers.

Run it with ``python -m benchmarks.compare`` (see :mod:`benchmarks.compare`). Not part of the
installed package: the peers (OMPL, DEAP, CMA-ES) are the optional ``bench`` extra.
"""
