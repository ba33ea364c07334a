"""
The paper's figures of a plan, written as PNG files (``trajga plot``, ``make figures``).

Tian & Collins (2004) argue with four kinds of pictures; :func:`write_figures` draws each for a
plan, one module per kind:

- ``world`` (:mod:`trajga_ros.viz.world`): the workspace, the path and the arm along it
  (Fig. 7a, 8, 11, 13);
- ``joint_space`` (:mod:`trajga_ros.viz.joint_space`): the configuration space with the
  obstacle regions and the joint path (Fig. 2, 7b);
- ``trajectory`` (:mod:`trajga_ros.viz.trajectory`): joint angles, velocities and
  accelerations against time, with their limits (Fig. 7c and the time parameterisation);
- ``convergence`` (:mod:`trajga_ros.viz.convergence`): best and mean ``T`` per generation,
  and the best path after a few generations (Fig. 9: 5, 100 and 500).

An infeasible plan gets every figure but ``trajectory``, with the reason in the title.
matplotlib is loaded by :mod:`trajga_ros.viz.mpl` when the first figure is drawn.
"""

from __future__ import annotations

from pathlib import Path
import re

from trajga_ros.io.scenario import Scenario
from trajga_ros.planning import PlanResult
from trajga_ros.viz.common import DPI, FIGURE_SIZES
from trajga_ros.viz.convergence import convergence_figure
from trajga_ros.viz.joint_space import joint_space_figure
from trajga_ros.viz.trajectory import trajectory_figure
from trajga_ros.viz.world import world_figure

#: The figures of a plan, in the order they are written.
FIGURE_KINDS = tuple(FIGURE_SIZES)
_DRAW = {'world': world_figure, 'joint_space': joint_space_figure,
         'trajectory': trajectory_figure, 'convergence': convergence_figure}


def figure_paths(scenario: Scenario, result: PlanResult, directory: str | Path
                 ) -> dict[str, Path]:
    """
    Name the files :func:`write_figures` writes: ``<DIR>/<scenario name>_<kind>.png``.

    :return: kind (see :data:`FIGURE_KINDS`) to path; no ``trajectory`` for an infeasible plan.
    """
    stem = re.sub(r'[^A-Za-z0-9_.-]+', '_', scenario.name).strip('._') or 'scenario'
    kinds = [kind for kind in FIGURE_KINDS if result.feasible or kind != 'trajectory']
    return {kind: Path(directory) / f'{stem}_{kind}.png' for kind in kinds}


def write_figures(scenario: Scenario, result: PlanResult, directory: str | Path, *,
                  dpi: int = DPI) -> dict[str, Path]:
    """
    Draw the figures of a plan and save them as PNG files, creating ``directory`` if needed.

    :param scenario: the scenario planned.
    :param result: its result, planned with
        :func:`trajga_ros.viz.convergence.snapshot_generations` for Fig. 9.
    :param directory: where to write.
    :param dpi: resolution; every PNG is ``FIGURE_SIZES[kind] * dpi`` pixels.
    :return: kind to path of the files written (see :func:`figure_paths`).
    :raises PlottingUnavailable: when matplotlib cannot be imported.
    :raises OSError: when the directory or a file cannot be written.
    """
    paths = figure_paths(scenario, result, directory)
    Path(directory).mkdir(parents=True, exist_ok=True)
    for kind, path in paths.items():
        _DRAW[kind](scenario, result).savefig(path, dpi=dpi)
    return paths
