"""
The ``convergence`` figure: the GA's progress, ``T`` per generation and the best path at a few.

The paper's Fig. 9 shows the best individual's path after generations 5, 100 and 500; a plan
records those paths when asked (:func:`snapshot_generations` gives the generations to ask
for).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray
from trajga_ros.ga import GAConfig
from trajga_ros.io.scenario import Scenario
from trajga_ros.planning import PlanningProblem, PlanResult
from trajga_ros.viz.common import (
    draw_ends,
    draw_scene,
    headline,
    new_figure,
    PATH_COLOR,
    set_world_limits,
    side_legend,
    TARGET_COLOR,
)
from trajga_ros.viz.mpl import require_matplotlib

FloatArray = NDArray[np.float64]

#: The generations whose best path the paper's Fig. 9 shows.
PAPER_SNAPSHOT_GENERATIONS = (5, 100, 500)


def snapshot_generations(config: GAConfig) -> tuple[int, ...]:
    """
    Choose the generations to record for the convergence figure.

    :param config: the GA settings of the run.
    :return: the paper's generations (Fig. 9) that the run can reach, its first and its last.
    """
    chosen = {g for g in PAPER_SNAPSHOT_GENERATIONS if g <= config.generations}
    # The first generation is the last one too when there is nothing to search (k = 0).
    return tuple(sorted(chosen | {1, config.generations}))


def convergence_figure(scenario: Scenario, result: PlanResult) -> Any:
    """
    Draw the GA's progress: ``T`` per generation, and the best path at a few (Fig. 9).

    Left: the best ``T`` so far and the mean ``T`` of the feasible individuals of each
    generation (deg), on a logarithmic generation axis; generations before the first feasible
    individual are shaded. Right: the best individual's end-effector path after the
    generations of :data:`PAPER_SNAPSHOT_GENERATIONS` the run reached (``result.snapshots``),
    and the path finally reported.

    :return: a ``matplotlib.figure.Figure`` on an Agg canvas.
    :raises PlottingUnavailable: when matplotlib cannot be imported.
    """
    mpl = require_matplotlib()
    problem = scenario.problem
    figure = new_figure(mpl, 'convergence')
    costs, paths = figure.subplots(1, 2, width_ratios=(1.0, 1.25))

    best = np.degrees(np.asarray(result.best_history, dtype=float))
    mean = np.degrees(np.asarray(result.mean_history, dtype=float))
    generations = np.arange(1, len(best) + 1)
    shown = _shown_snapshots(problem, result)
    colormap = mpl.colormaps['plasma']
    snapshot_colors = [colormap(0.8 * i / max(len(shown) - 1, 1)) for i in range(len(shown))]
    infeasible = ~np.isfinite(best)
    costs.plot(generations, np.where(np.isfinite(mean), mean, np.nan), '-', color='0.55',
               linewidth=1.0, label='mean T of the feasible individuals')
    costs.plot(generations, np.where(infeasible, np.nan, best), '-', color=PATH_COLOR,
               linewidth=2.0, label='best T so far')
    if len(best) == 0:
        costs.text(0.5, 0.5, f'no generation run ({result.stop_reason or "-"})',
                   transform=costs.transAxes, ha='center', va='center', fontsize='large')
        costs.set_yticks([])
    elif infeasible.all():
        costs.text(0.5, 0.5, 'no feasible individual\nin any generation',
                   transform=costs.transAxes, ha='center', va='center', fontsize='large',
                   color=TARGET_COLOR)
        costs.axvspan(0.5, len(best) + 0.5, color=TARGET_COLOR, alpha=0.12)
        costs.set_yticks([])
    elif infeasible.any():
        first = int(np.argmin(infeasible)) + 1
        costs.axvspan(0.5, first - 0.5, color=TARGET_COLOR, alpha=0.15,
                      label='no feasible individual yet')
    for (generation, _, _), color in zip(shown, snapshot_colors):
        costs.axvline(generation, color=color, linestyle=':', linewidth=1.5)
    if len(best) > 1:
        costs.set_xscale('log')
    costs.set_xlim(0.8, max(len(best), 1) * 1.25)
    if len(best) and not infeasible.all():
        # The whole best curve, and the mean where it is not far above it.
        low = float(np.nanmin(best[~infeasible]))
        high = float(np.nanmax(best[~infeasible]))
        high = max(high, low + 1.0)
        margin = 0.05 * (high - low)
        costs.set_ylim(low - margin, high + 4.0 * margin)
    costs.set_xlabel('generation (log scale)' if len(best) > 1 else 'generation')
    costs.set_ylabel('T = mu T1 + (1 - mu) T2 (deg)')
    costs.set_title(f'T per generation ({result.generations} generations, stopped by '
                    f'{result.stop_reason or "-"})', fontsize='medium')
    costs.grid(True, which='both', alpha=0.25)
    if len(best) and not infeasible.all():
        costs.legend(loc='upper right', fontsize='small')

    draw_scene(mpl, paths, scenario, full_legend=False)
    points = [problem.start, problem.target, np.zeros(2)]
    for i, ((_, path, label), color) in enumerate(zip(shown, snapshot_colors)):
        # Later paths are drawn thinner on top, so that equal ones stay visible.
        width = 1.6 + 1.2 * (len(shown) - 1 - i)
        paths.plot(path[:, 0], path[:, 1], '-', color=color, linewidth=width, label=label,
                   zorder=3 + i, solid_capstyle='round')
        points.append(path)
    draw_ends(paths, problem.start, problem.target, labels=False)
    set_world_limits(paths, problem.arm, np.vstack([np.reshape(p, (-1, 2)) for p in points]))
    paths.set_title('end-effector path of the best individual so far (Fig. 9)',
                    fontsize='medium')
    side_legend(paths)
    headline(figure, scenario, result)
    return figure


def _shown_snapshots(problem: PlanningProblem, result: PlanResult
                     ) -> list[tuple[int, FloatArray, str]]:
    """
    Pick the paths of the convergence figure: ``(generation, path, label)``, oldest first.

    The paper's generations the run reached, then the last one: the reported path when the
    plan is feasible, else the best (colliding) individual's.
    """
    last = result.generations

    def label(generation: int) -> str:
        if not 1 <= generation <= len(result.best_history):
            return 'no search (nothing to choose)'
        cost = result.best_history[generation - 1]
        what = f'T = {math.degrees(cost):.1f} deg' if math.isfinite(cost) else 'colliding'
        return f'generation {generation}: {what}'

    shown = [(generation, result.snapshots[generation], label(generation))
             for generation in sorted(result.snapshots)
             if generation in PAPER_SNAPSHOT_GENERATIONS and generation < last]
    if result.feasible and len(result.ee_path):
        # The reported path is the best one sampled densely: its T differs a little.
        dense = f'\n(reported path, {problem.dense_factor}x denser: {result.cost_deg:.1f} deg)'
        shown.append((last, result.ee_path, label(last) + dense))
    elif last in result.snapshots:
        shown.append((last, result.snapshots[last], label(last)))
    return shown
