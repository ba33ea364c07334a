"""
When the GA finds no collision-free path: search the joint space itself, or prove there is none.

Grids of growing resolution are tried in turn (about :data:`LEVELS` nodes each, up to
``max_nodes``). At each one the certified search (:func:`trajga_ros.planning.cspace.search`,
with the execution margin, so that its path passes the final check) looks for a path; when it
finds none, the optimistic model (:func:`trajga_ros.planning.proof.prove_no_path`, with the
scene's own clearance) tries to prove that none exists. The first path or proof ends the search;
so do the time budget and a request to stop. What is left undecided is reported as such: "none
found within the budget", never as a proof.

**Two joints.** This module is part of the paper's task-space planner for the planar two-link
arm (:mod:`trajga_ros.robot.two_link`): it assumes two joints and that arm's geometry.
"""

from __future__ import annotations

from dataclasses import dataclass
import math
import time
from typing import Callable

import numpy as np
from numpy.typing import NDArray
from trajga_ros.core.objective import joint_weights
from trajga_ros.planning import cspace
from trajga_ros.planning.problem import PlanningProblem
from trajga_ros.planning.proof import prove_no_path

FloatArray = NDArray[np.float64]

#: Nodes of the successive grids (each about four times the last: cells half as wide).
LEVELS = (2_000, 8_000, 32_000, 128_000, 512_000)


@dataclass(frozen=True)
class JointSearch:
    """
    What the search of the joint space found.

    :ivar grid: the certified grid path found, or None.
    :ivar proven: True when no collision-free path exists (the optimistic model's proof).
    :ivar stopped: True when the budget or a request to stop ended the search undecided.
    :ivar cell_deg: the finest cell size (deg, joint 1) tried.
    :ivar cells: ``(n1, n2)`` cells of the finest grid tried.
    :ivar elapsed_s: wall time (s).
    """

    grid: cspace.GridPath | None
    proven: bool
    stopped: bool
    cell_deg: float
    cells: tuple[int, int]
    elapsed_s: float

    @property
    def found(self) -> bool:
        """True when a certified path was found."""
        return self.grid is not None

    def reason(self) -> str:
        """Say what the search established, for a failure's reason."""
        n1, n2 = self.cells
        if self.proven:
            return (f'no collision-free path exists (proven: an optimistic model of the joint '
                    f'space on {n1} x {n2} cells, which holds every collision-free path, joins '
                    f'no start configuration to a target one)')
        why = 'stopped' if self.stopped else 'none found'
        return (f'{why} within the budget: no certified path on a joint-space grid of '
                f'{self.cell_deg:.2g} deg cells, and no proof that none exists (a way narrower '
                f'than the cells may exist)')


def search_joint_space(problem: PlanningProblem, starts: FloatArray, targets: FloatArray, *,
                       deadline: float = math.inf, max_nodes: int = LEVELS[-1],
                       should_stop: Callable[[], bool] | None = None) -> JointSearch:
    """
    Look for a certified path from any start to any target, or a proof that none exists.

    :param problem: the request (arm, scene, ``mu``, margins).
    :param starts: start configurations (rad), shape ``(s, 2)``.
    :param targets: target configurations (rad), shape ``(t, 2)``.
    :param deadline: ``time.perf_counter()`` value after which no new grid is started and the
        current one is abandoned.
    :param max_nodes: the most nodes of a grid.
    :param should_stop: polled during the search; True abandons it (``stopped``).
    :return: the path, the proof, or neither.
    """
    started = time.perf_counter()
    arm, weights = problem.arm, joint_weights(problem.mu)

    def stop() -> bool:
        return time.perf_counter() > deadline or (should_stop is not None and should_stop())

    cell_deg, cells, stopped = math.nan, (0, 0), False
    for nodes in [n for n in LEVELS if n <= max_nodes] or [max_nodes]:
        if stop():
            stopped = True
            break
        resolution = cspace.resolution_for(arm.joint_limits, nodes)
        found = cspace.search(arm, problem.scene, weights, starts, targets, resolution,
                              problem.execution_margin, should_stop=stop)
        if found is None:
            stopped = True
            break
        cell_deg = math.degrees(found.steps[0])
        axes = cspace.grid_axes(arm.joint_limits, resolution)
        cells = (len(axes[0]) - 1, len(axes[1]) - 1)
        if found.found:
            return JointSearch(found, False, False, cell_deg, cells,
                               time.perf_counter() - started)
        proof = prove_no_path(arm, problem.scene, starts, targets, resolution,
                              should_stop=stop)
        if proof is None:
            stopped = True
            break
        if proof.proven:
            return JointSearch(None, True, False, cell_deg, cells,
                               time.perf_counter() - started)
    return JointSearch(None, False, stopped, cell_deg, cells, time.perf_counter() - started)
