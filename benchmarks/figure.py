"""The comparison's ``comparison.png``: ``T / T_opt`` against planning time, every run."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from benchmarks.summary import planner_names

#: Colour and marker of each planner in the plot (families share a hue).
_STYLE = {
    'trajga default': ('#1f4e99', 'o'), 'trajga paper': ('#6fa8dc', 'o'),
    'OMPL RRTConnect+simplify': ('#38761d', 's'), 'OMPL RRT* 0.1 s': ('#b6d7a8', '^'),
    'OMPL RRT* 0.3 s': ('#6aa84f', '^'), 'OMPL RRT* 1 s': ('#274e13', '^'),
    'DE (scipy)': ('#b45f06', 'D'), 'CMA-ES (cma)': ('#c27ba0', 'D'),
    'plain GA (DEAP)': ('#666666', 'v'), 'grid optimum': ('#000000', 'X'),
}


def plot(rows: list[dict[str, Any]], path: Path, unsolvable: set[str]) -> None:
    """Draw T/T_opt against planning time (log axis): paper cases and random set side by side."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    ceiling = 1.3
    planners = planner_names(rows)
    figure, axes = plt.subplots(1, 2, figsize=(13, 5.8), dpi=100, sharey=True)
    for axis, group, title in ((axes[0], 'paper', 'paper cases'),
                               (axes[1], 'random', 'random set, solvable scenes')):
        for planner in planners:
            ok = [row for row in rows if row['planner'] == planner and row['success']
                  and row['group'] == group and row['ratio'] is not None
                  and row['scene'] not in unsolvable]
            if not ok:
                continue
            colour, marker = _STYLE.get(planner, ('#999999', 'o'))
            times = np.array([row['plan_time_s'] for row in ok])
            ratios = np.array([row['ratio'] for row in ok])
            axis.scatter(times, np.minimum(ratios, ceiling), s=16, alpha=0.35, color=colour,
                         marker=marker, linewidths=0)
            axis.scatter([np.median(times)], [min(float(np.median(ratios)), ceiling)], s=150,
                         color=colour, marker=marker, edgecolors='white', linewidths=1.2,
                         zorder=3, label=planner)
        axis.set_xscale('log')
        axis.set_ylim(0.97, ceiling + 0.01)
        axis.axhline(1.0, color='grey', linewidth=0.8, linestyle='--')
        axis.set_xlabel('planning time (s, log scale)')
        axis.set_title(title)
        axis.grid(True, which='both', alpha=0.3)
    axes[0].set_ylabel(f'T / T_opt (grid optimum = 1; clipped at {ceiling})')
    handles, labels = axes[0].get_legend_handles_labels()
    more = [(h, lab) for h, lab in zip(*axes[1].get_legend_handles_labels()) if lab not in labels]
    for handle, label in more:
        handles.append(handle)
        labels.append(label)
    figure.legend(handles, labels, loc='lower center', ncol=5, fontsize=9, frameon=False)
    figure.suptitle('Path cost against planning time: every successful run (small), median '
                    '(large)')
    figure.tight_layout(rect=(0, 0.1, 1, 1))
    figure.savefig(path)
    plt.close(figure)
