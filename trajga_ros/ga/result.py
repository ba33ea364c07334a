"""
What one GA run returns (:class:`GAResult`), and when it counts as stagnating.

Shared by the numpy engine (:mod:`trajga_ros.ga.engine`) and the compiled loop
(:mod:`trajga_ros.ga.compiled`), which import it and not each other.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]

#: An improvement of the best cost smaller than this fraction does not reset the stagnation
#: count: the GA would otherwise polish the last digits for many generations.
STAGNATION_TOLERANCE = 1e-3


@dataclass
class GAResult:
    """
    The outcome of one run of :func:`trajga_ros.ga.engine.run_ga`.

    The defaults are those of a run before its first generation: nothing found yet.

    :ivar best: best parameters found, shape ``(genes,)``.
    :ivar best_cost: its cost.
    :ivar best_violation: its violation (0: feasible).
    :ivar candidates: the best distinct individuals seen, best first, shape ``(c, genes)``,
        with their costs and violations: fallbacks when a caller's final check refuses the best.
    :ivar best_history: best cost so far after each generation (inf while none is feasible).
    :ivar mean_history: mean cost of the feasible individuals of each generation (nan if none).
    :ivar feasible_history: fraction of feasible individuals in each generation.
    :ivar generations: generations evaluated.
    :ivar evaluations: individuals scored (population x generations).
    :ivar unique_evaluations: distinct chromosomes evaluated (a repeat reuses its score).
    :ivar snapshots: the best parameters so far after the generations asked for.
    :ivar stop_reason: ``'generations'``, ``'stagnation'``, ``'time'`` or ``'cancelled'``.
    :ivar elapsed: wall time (s).
    :ivar compiled: whether the compiled loop ran (else the numpy reference).
    """

    best: FloatArray = field(default_factory=lambda: np.zeros(0))
    best_cost: float = math.inf
    best_violation: float = math.inf
    candidates: FloatArray = field(default_factory=lambda: np.zeros((0, 0)))
    candidate_costs: FloatArray = field(default_factory=lambda: np.zeros(0))
    candidate_violations: FloatArray = field(default_factory=lambda: np.zeros(0))
    best_history: list[float] = field(default_factory=list)
    mean_history: list[float] = field(default_factory=list)
    feasible_history: list[float] = field(default_factory=list)
    generations: int = 0
    evaluations: int = 0
    unique_evaluations: int = 0
    snapshots: dict[int, FloatArray] = field(default_factory=dict)
    stop_reason: str = 'generations'
    elapsed: float = 0.0
    compiled: bool = False

    @property
    def feasible(self) -> bool:
        """True when the best individual satisfies every constraint."""
        return self.best_violation == 0.0
