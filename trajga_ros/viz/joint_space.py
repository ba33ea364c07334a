"""
The ``joint_space`` figure: the configuration space, its obstacle regions and the joint path.

The paper's Fig. 2 and 7b: the region where some link is within the clearance of each
obstacle, sampled on a joint grid (:func:`trajga_ros.planning.analysis.joint_space_occupancy`),
the joint limits and the joint path, in degrees.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from trajga_ros.io.scenario import Scenario
from trajga_ros.planning import PlanResult
from trajga_ros.planning.analysis import JOINT_GRID_STEP_DEG, joint_space_occupancy
from trajga_ros.viz.common import (
    headline,
    INTERIOR_COLOR,
    new_figure,
    obstacle_color,
    PATH_COLOR,
    side_legend,
    START_COLOR,
    TARGET_COLOR,
)
from trajga_ros.viz.mpl import require_matplotlib


def joint_space_figure(scenario: Scenario, result: PlanResult) -> Any:
    """
    Draw the configuration space with the obstacle regions and the joint path (Fig. 2, 7b).

    Each obstacle's region (configurations where some link is within the clearance of it) is
    sampled by :func:`joint_space_occupancy` on a :data:`JOINT_GRID_STEP_DEG` grid over the
    joint limits and some margin; the limits are the dashed rectangle.

    :return: a ``matplotlib.figure.Figure`` on an Agg canvas.
    :raises PlottingUnavailable: when matplotlib cannot be imported.
    """
    mpl = require_matplotlib()
    problem = scenario.problem
    arm, scene = problem.arm, problem.scene
    figure = new_figure(mpl, 'joint_space')
    axes = figure.add_subplot()
    theta1, theta2, occupied = joint_space_occupancy(arm, scene)
    extent = (*np.degrees(theta1[[0, -1]]), *np.degrees(theta2[[0, -1]]))
    cell = np.degrees(theta1[1] - theta1[0]) / 2.0, np.degrees(theta2[1] - theta2[0]) / 2.0
    extent = (extent[0] - cell[0], extent[1] + cell[0], extent[2] - cell[1], extent[3] + cell[1])
    image = np.zeros(occupied.shape[1:] + (4,))
    outside = ~arm.within_limits(np.stack(np.meshgrid(theta1, theta2), axis=-1))
    image[outside] = mpl.colors.to_rgba('0.85', 0.7)
    axes.fill_between([], [], color=image[outside][0] if outside.any() else '0.85',
                      label='outside the joint limits')
    for i, (region, point) in enumerate(zip(occupied, scene.obstacles)):
        if not region.any():
            continue  # out of reach
        color = mpl.colors.to_rgba(obstacle_color(i), 0.75)
        image[region] = color
        axes.fill_between([], [], color=color, label=f'region of obstacle ({point[0]:g}, '
                                                     f'{point[1]:g})')
    axes.imshow(image, origin='lower', extent=extent, aspect='auto', interpolation='nearest',
                zorder=1)
    lower, upper = np.degrees(arm.joint_limits[:, 0]), np.degrees(arm.joint_limits[:, 1])
    axes.add_patch(mpl.patches.Rectangle(tuple(lower), *(upper - lower), fill=False,
                                         linestyle='--', edgecolor='0.3', linewidth=1.2,
                                         label='joint limits', zorder=2))
    if len(result.joint_path):
        q = np.degrees(result.joint_path)
        axes.plot(q[:, 0], q[:, 1], '-', color=PATH_COLOR, linewidth=2.2, label='joint path',
                  zorder=3)
    elif result.snapshots:
        last = max(result.snapshots)
        q = np.degrees(arm.inverse(result.snapshots[last]))
        axes.plot(q[:, 0], q[:, 1], '--', color=PATH_COLOR, linewidth=1.5,
                  label=f'best candidate (colliding), generation {last}', zorder=3)
    if len(result.interior_points):
        q = np.degrees(arm.inverse(result.interior_points))
        which = 'interior points' if result.feasible else 'its interior points'
        axes.plot(q[:, 0], q[:, 1], 's', color=INTERIOR_COLOR, markersize=7,
                  markeredgecolor='black', label=which, zorder=5)
    q_start, q_target = np.degrees(arm.inverse(problem.start)), np.degrees(arm.inverse(
        problem.target))
    axes.plot(*q_start, 'o', color=START_COLOR, markersize=9, markeredgecolor='black',
              label=f'start ({q_start[0]:.1f}, {q_start[1]:.1f}) deg', zorder=6)
    axes.plot(*q_target, '*', color=TARGET_COLOR, markersize=15, markeredgecolor='black',
              label=f'target ({q_target[0]:.1f}, {q_target[1]:.1f}) deg', zorder=6)
    axes.set_xlim(extent[0], extent[1])
    axes.set_ylim(extent[2], extent[3])
    axes.set_xlabel('joint 1, theta1 (deg)')
    axes.set_ylabel('joint 2, theta2 (deg)')
    axes.grid(True, alpha=0.25)
    axes.set_title(f'joint space: both links, clearance {scene.clearance:g} m, '
                   f'{JOINT_GRID_STEP_DEG:g} deg grid', fontsize='medium')
    side_legend(axes)
    headline(figure, scenario, result)
    return figure
