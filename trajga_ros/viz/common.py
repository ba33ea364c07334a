"""
What the figures share: their sizes, colours, the scene they are drawn on and their titles.

Angles are shown in degrees, lengths in metres, times in seconds; the core's radians are
converted in the figures only.
"""

from __future__ import annotations

import textwrap
from typing import Any

import numpy as np
from numpy.typing import NDArray
from trajga_ros.io.scenario import Scenario
from trajga_ros.io.serialize import cost_text
from trajga_ros.planning import PlanResult
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.viz.mpl import Matplotlib

FloatArray = NDArray[np.float64]

#: Resolution (dots per inch) of the PNG files.
DPI = 120
#: Size (inches) of every figure: a PNG is ``size * dpi`` pixels, whatever the scenario.
FIGURE_SIZES: dict[str, tuple[float, float]] = {
    'world': (10.0, 5.5),
    'joint_space': (8.0, 6.0),
    'trajectory': (8.0, 8.0),
    'convergence': (13.0, 5.0),
}

START_COLOR = 'tab:green'
TARGET_COLOR = 'tab:red'
PATH_COLOR = 'tab:blue'
INTERIOR_COLOR = 'tab:orange'
_OBSTACLE_COLORS = ('black', 'tab:purple', 'tab:brown', 'tab:olive', 'tab:cyan', 'tab:pink')


def new_figure(mpl: Matplotlib, kind: str) -> Any:
    """Return an empty figure of the size of ``kind`` (a key of :data:`FIGURE_SIZES`)."""
    # 'compressed' places the legend of an equal-aspect axes next to it, not off the page.
    return mpl.figure(FIGURE_SIZES[kind], 'compressed' if kind == 'world' else 'constrained')


def obstacle_color(i: int) -> str:
    """Return the colour of obstacle ``i`` (the same in every figure)."""
    return _OBSTACLE_COLORS[i % len(_OBSTACLE_COLORS)]


def headline(figure: Any, scenario: Scenario, result: PlanResult) -> None:
    """Title a figure: the scenario, the outcome and T, or why there is no path."""
    if result.feasible:
        text = f'{scenario.name}: {cost_text(result)} (seed {result.seed})'
    else:
        text = f'{scenario.name}: no path ({result.outcome.value}, seed {result.seed}): ' \
               f'{result.reason}'
    # About ten characters of the title's font per inch of figure.
    figure.suptitle(textwrap.fill(text, width=int(figure.get_figwidth() * 10)))


def draw_scene(mpl: Matplotlib, axes: Any, scenario: Scenario, full_legend: bool = True
               ) -> None:
    """Draw the reach circles, the base and the obstacles (one legend entry if not full)."""
    problem = scenario.problem
    arm, scene = problem.arm, problem.scene
    for radius, name, style in ((arm.outer_radius, 'R1', '--'), (arm.inner_radius, 'R3', ':')):
        if radius > 0.0:
            label = f'reach {name} = {radius:g} m' if full_legend else None
            axes.add_patch(mpl.patches.Circle((0.0, 0.0), radius, fill=False, linestyle=style,
                                              edgecolor='0.5', linewidth=1.0, label=label,
                                              zorder=1))
    axes.plot(0.0, 0.0, 'k^', markersize=8, label='base' if full_legend else None, zorder=4)
    reach = arm.outer_radius + scene.clearance
    for i, point in enumerate(scene.obstacles):
        color = obstacle_color(i)
        far = ', out of reach' if np.hypot(*point) > reach else ''
        label = f'obstacle ({point[0]:g}, {point[1]:g}){far}' if full_legend else \
            ('obstacles' if i == 0 else None)
        axes.plot(*point, 'X', color=color, markersize=10, markeredgecolor='white', label=label,
                  zorder=6)
        if scene.clearance > 0.0:
            axes.add_patch(mpl.patches.Circle(tuple(point), scene.clearance, color=color,
                                              alpha=0.25, zorder=1))
    if scene.clearance > 0.0 and len(scene.obstacles):
        axes.fill_between([], [], color='0.3', alpha=0.25,
                          label=f'clearance {scene.clearance:g} m')
    axes.set_aspect('equal')
    axes.set_xlabel('x (m)')
    axes.set_ylabel('y (m)')
    axes.grid(True, alpha=0.25)


def draw_ends(axes: Any, start: FloatArray, target: FloatArray, labels: bool = True) -> None:
    """Mark the start (circle) and the target (star) of the end-effector (m)."""
    axes.plot(*start, 'o', color=START_COLOR, markersize=10, markeredgecolor='black',
              label=f'start ({start[0]:g}, {start[1]:g})' if labels else None, zorder=7)
    axes.plot(*target, '*', color=TARGET_COLOR, markersize=16, markeredgecolor='black',
              label=f'target ({target[0]:g}, {target[1]:g})' if labels else None, zorder=7)


def set_world_limits(axes: Any, arm: TwoLinkArm, points: FloatArray) -> None:
    """Frame the reach circle, cut at the base's height when nothing drawn goes beyond it."""
    reach = arm.outer_radius
    pad = 0.08 * reach
    axes.set_xlim(-reach - pad, reach + pad)
    finite = points[np.all(np.isfinite(points), axis=1)]
    low = float(finite[:, 1].min()) if len(finite) else -reach
    high = float(finite[:, 1].max()) if len(finite) else reach
    bottom = -reach if low < -0.5 * reach else min(low, 0.0)
    top = reach if high > -0.5 * reach else max(high, 0.0)
    axes.set_ylim(bottom - pad, top + pad)


def side_legend(axes: Any) -> None:
    """Place the legend of ``axes`` to its right, at the top."""
    axes.legend(loc='upper left', bbox_to_anchor=(1.02, 1.0), fontsize='small',
                borderaxespad=0.0)
