"""
What a planning request produced: the outcome, the path and trajectory, and the GA's run.

The GA's own record (histories, generations, evaluations, stop reason) is not copied: the
result holds the :class:`trajga_ros.ga.GAResult` and reads those names from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
import math

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import Trajectory
from trajga_ros.ga import GAResult

FloatArray = NDArray[np.float64]

#: What can produce a reported path, for the two-link arm and for chains alike: the GA's Hermite
#: path (``'ga'``); the GA seeded with a path the joint-space search found (``'seeded_ga'``); the
#: straight joint motion, the least ``T`` between the two ends, when it is collision-free
#: (``'straight_joint_motion'``); the certified grid path itself, when the smooth model could
#: not follow it (``'joint_space_grid'``); the start itself when it is the target
#: (``'trivial'``). Chains only (:mod:`trajga_ros.planning.joint_space`): a seed polished without
#: a GA run (``'seed_polished'``); the certified RRT-Connect polyline (``'rrt_connect'``); the
#: Hermite path through its waypoints, polished without a GA run (``'rrt_connect_smoothed'``).
#: Planar chains in task space (:mod:`trajga_ros.planning.task_space_chain`): the GA over the
#: tip's Hermite path and the redundant link angles (``'task_space_ga'``), or one of its seeds
#: polished without a GA run (``'task_space_seed_polished'``).
PATH_SOURCES = ('ga', 'seeded_ga', 'straight_joint_motion', 'joint_space_grid', 'trivial',
                'seed_polished', 'rrt_connect', 'rrt_connect_smoothed', 'task_space_ga',
                'task_space_seed_polished')


@dataclass
class PlanResult:
    """
    What a planning request produced. Angles in radians, lengths in metres, times in seconds.

    :ivar outcome: how the request ended.
    :ivar reason: a human-readable reason, empty on success.
    :ivar cost: ``T`` of the reported joint path (rad), inf when there is none.
    :ivar joint_path: joint angles from start to target, shape ``(n, dof)``, collision-free
        when executed piecewise linearly; empty when infeasible.
    :ivar ee_path: end-effector positions of the joint path, shape ``(n, 2)``.
    :ivar interior_points: the interior points of the best candidate, shape ``(k, 2)``.
    :ivar trajectory: the time-parameterised joint path (None when infeasible).
    :ivar note: a remark on a success, e.g. that the time budget ended the search early.
    :ivar snapshots: best end-effector path so far (``(steps + 1, 2)``, m) after the
        generations asked for (the GA's own snapshots are its parameters).
    :ivar plan_time_s: wall time of the planning, the GA included, the timing not.
    :ivar timing_time_s: wall time of the time parameterisation.
    :ivar seed: the GA's seed (drawn when the settings had none), None when unknown.
    :ivar ga: the GA's run; None when none ran (a refused end, a trivial plan).
    :ivar proven_infeasible: True when NO_VALID_PATH is a proof that no collision-free path
        exists (:mod:`trajga_ros.planning.proof`), False when none was found within the budget
        (and on every other outcome).
    :ivar path_source: what produced the reported path (:data:`PATH_SOURCES`); ``''`` when
        there is none.
    """

    outcome: Outcome
    reason: str = ''
    cost: float = math.inf
    joint_path: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    ee_path: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    interior_points: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    trajectory: Trajectory | None = None
    note: str = ''
    snapshots: dict[int, FloatArray] = field(default_factory=dict)
    plan_time_s: float = 0.0
    timing_time_s: float = 0.0
    seed: int | None = None
    ga: GAResult | None = None
    proven_infeasible: bool = False
    path_source: str = ''

    @property
    def feasible(self) -> bool:
        """True when a collision-free path was found."""
        return self.outcome is Outcome.SUCCEEDED

    @property
    def cost_deg(self) -> float:
        """``T`` in degrees."""
        return math.degrees(self.cost)

    @property
    def generations(self) -> int:
        """Generations the GA evaluated (0 when none ran)."""
        return self.ga.generations if self.ga else 0

    @property
    def evaluations(self) -> int:
        """Candidates the GA scored, repeats included (0 when none ran)."""
        return self.ga.evaluations if self.ga else 0

    @property
    def unique_evaluations(self) -> int:
        """Distinct chromosomes the GA scored (0 when none ran)."""
        return self.ga.unique_evaluations if self.ga else 0

    @property
    def best_history(self) -> list[float]:
        """Best feasible T so far (rad) after each generation, inf before any."""
        return self.ga.best_history if self.ga else []

    @property
    def mean_history(self) -> list[float]:
        """Mean T (rad) of each generation's feasible individuals (nan if none)."""
        return self.ga.mean_history if self.ga else []

    @property
    def feasible_history(self) -> list[float]:
        """Fraction of feasible individuals in each generation."""
        return self.ga.feasible_history if self.ga else []

    @property
    def stop_reason(self) -> str:
        """
        What ended the GA (see :class:`trajga_ros.ga.GAResult`).

        Without a GA run: ``'trivial'`` for a success (start and target coincide), ``''``
        otherwise (the request was refused before the search).
        """
        if self.ga:
            return self.ga.stop_reason
        return 'trivial' if self.outcome is Outcome.SUCCEEDED else ''


def success_note(source_note: str, ga: GAResult | None) -> str:
    """
    Write a successful plan's note: what produced the path, and whether the search stopped early.

    :param source_note: the words for the path's source ('' for none).
    :param ga: the GA run that produced the path, if any (its ``stop_reason`` is read).
    :return: the notes joined by ``'; '`` ('' when there is nothing to say).
    """
    notes = [source_note]
    stop = ga.stop_reason if ga else ''
    if stop in ('time', 'cancelled'):
        why = 'time budget reached' if stop == 'time' else 'preempted'
        notes.append(f'stopped early ({why}); this is the best collision-free path found so '
                     f'far')
    return '; '.join(note for note in notes if note)
