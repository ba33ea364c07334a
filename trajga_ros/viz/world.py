"""
The ``world`` figure: the workspace with the path and the arm along it (Fig. 7a, 8, 11, 13).

Reach circles R1 and R3, the obstacles with their clearance, start, target, interior points,
the end-effector path and the arm at several instants along it; an infeasible plan shows the
best (colliding) candidate's path and where it first fails.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from trajga_ros.io.scenario import Scenario
from trajga_ros.planning import PlanResult
from trajga_ros.planning.analysis import first_violation
from trajga_ros.viz.common import (
    draw_ends,
    draw_scene,
    headline,
    INTERIOR_COLOR,
    new_figure,
    PATH_COLOR,
    set_world_limits,
    side_legend,
    START_COLOR,
    TARGET_COLOR,
)
from trajga_ros.viz.mpl import require_matplotlib

#: Arm configurations drawn along the path, start and target included.
ARM_POSES = 12


def world_figure(scenario: Scenario, result: PlanResult) -> Any:
    """
    Draw the workspace with the path and the arm along it (the paper's Fig. 7a and 8).

    The arm is drawn at :data:`ARM_POSES` instants equally spaced in time, coloured by the time
    from the start; an infeasible plan shows the best (colliding) candidate's path instead.

    :return: a ``matplotlib.figure.Figure`` on an Agg canvas.
    :raises PlottingUnavailable: when matplotlib cannot be imported.
    """
    mpl = require_matplotlib()
    problem = scenario.problem
    arm = problem.arm
    figure = new_figure(mpl, 'world')
    axes = figure.add_subplot()
    draw_scene(mpl, axes, scenario)
    shown = [problem.start, problem.target, np.zeros(2)]

    trajectory = result.trajectory
    if result.feasible and trajectory is not None and len(trajectory.t) > 1:
        times = np.linspace(0.0, trajectory.duration, ARM_POSES)
        poses = np.stack([np.interp(times, trajectory.t, trajectory.q[:, j])
                          for j in range(arm.dof)], axis=-1)
        colormap = mpl.colormaps['viridis']
        norm = mpl.colors.Normalize(0.0, trajectory.duration)
        for time, q in zip(times, poses):
            points = arm.joint_positions(q)
            axes.plot(points[:, 0], points[:, 1], '-o', color=colormap(norm(time)),
                      linewidth=1.2, markersize=3, alpha=0.8, zorder=2)
            shown.append(points)
        colorbar = figure.colorbar(mpl.ScalarMappable(norm=norm, cmap=colormap), ax=axes,
                                   location='bottom', shrink=0.5, aspect=40, pad=0.02)
        colorbar.set_label('time from start of the arm poses (s)')
        axes.plot([], [], '-o', color=colormap(0.5), linewidth=1.2, markersize=3,
                  label=f'arm at {ARM_POSES} equal times')
    if len(result.ee_path):
        axes.plot(result.ee_path[:, 0], result.ee_path[:, 1], '-', color=PATH_COLOR,
                  linewidth=2.2, label='end-effector path', zorder=3)
        shown.append(result.ee_path)
    elif result.snapshots:
        last = max(result.snapshots)
        path = result.snapshots[last]
        axes.plot(path[:, 0], path[:, 1], '--', color=PATH_COLOR, linewidth=1.5,
                  label=f'best candidate (colliding), generation {last}', zorder=3)
        shown.append(path)
        for q, color, label in ((arm.inverse(problem.start), START_COLOR, 'arm at the start'),
                                (arm.inverse(problem.target), TARGET_COLOR,
                                 'arm at the target')):
            points = arm.joint_positions(q)
            axes.plot(points[:, 0], points[:, 1], '-o', color=color, linewidth=2.5,
                      markersize=4, alpha=0.6, label=label, zorder=2)
        violation = first_violation(problem.arm, problem.scene, path)
        if violation is not None:
            step, q, what = violation
            points = arm.joint_positions(q)
            axes.plot(points[:, 0], points[:, 1], '-o', color='black', linewidth=2.5,
                      markersize=4, label=f'arm at step {step}: {what}', zorder=4)
            shown.append(points)
    if len(result.interior_points):
        points = result.interior_points
        which = 'interior points' if result.feasible else 'its interior points'
        axes.plot(points[:, 0], points[:, 1], 's', color=INTERIOR_COLOR, markersize=7,
                  markeredgecolor='black', label=which, zorder=5)
        shown.append(points)
    draw_ends(axes, problem.start, problem.target)
    set_world_limits(axes, arm, np.vstack([np.reshape(p, (-1, 2)) for p in shown]))
    axes.set_title('world space', fontsize='medium')
    side_legend(axes)
    headline(figure, scenario, result)
    return figure
