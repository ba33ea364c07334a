"""
The ``replanning`` figure: one replan while the arm moves, in world space.

The obstacles known at the start (with their clearance), the original plan's end-effector path,
the obstacle that appeared mid-motion, the arm where it was stopped, the new plan's path from
there, and the end-effector path the arm actually executed (from its joint states). Drawn from
the figures ``benchmarks/replanning.py`` records of a trial (joint angles in rad, points in m).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.viz.common import PATH_COLOR, START_COLOR
from trajga_ros.viz.mpl import require_matplotlib


def replanning_figure(trial: dict[str, Any], obstacles: Any, clearance: float,
                      arm: TwoLinkArm | None = None) -> Any:
    """
    Draw one trial: original path, the new obstacle, the stop, the new path, the executed one.

    :param trial: ``original``, ``new``, ``executed`` (joint paths, rad, ``(n, 2)``),
        ``obstacle`` (the new one, m), ``stop`` (joint angles where the arm came to rest, rad).
    :param obstacles: the obstacles known at the start (m), ``(n, 2)``.
    :param clearance: m kept from every obstacle (drawn as a circle around it).
    :return: a ``matplotlib.figure.Figure`` on an Agg canvas.
    """
    mpl = require_matplotlib()
    arm = arm or TwoLinkArm()
    figure = mpl.figure((10.0, 4.8), 'compressed')
    axes = figure.add_subplot()
    axes.add_patch(mpl.patches.Circle((0.0, 0.0), arm.outer_radius, fill=False,
                                      linestyle='--', edgecolor='0.6', label='reach'))

    def tip(q: Any) -> np.ndarray:
        q = np.asarray(q, float).reshape(-1, 2)
        return arm.joint_positions(q)[:, -1] if len(q) else np.zeros((0, 2))

    def arm_at(q: Any, color: str, label: str, style: str = '-o') -> None:
        points = arm.joint_positions(np.asarray(q, float))
        axes.plot(points[:, 0], points[:, 1], style, color=color, linewidth=2.5,
                  markersize=4, label=label, zorder=4)

    for i, (x, y) in enumerate(np.asarray(obstacles, float).reshape(-1, 2)):
        axes.add_patch(mpl.patches.Circle((x, y), max(clearance, 0.01), color='0.3',
                                          label='obstacles at the start' if i == 0 else None))
    original, new = tip(trial['original']), tip(trial['new'])
    executed = tip(trial['executed'])
    axes.plot(original[:, 0], original[:, 1], '--', color=PATH_COLOR, linewidth=1.8,
              label='original path (end effector)')
    x, y = trial['obstacle']
    axes.add_patch(mpl.patches.Circle((x, y), max(clearance, 0.01), color='red', zorder=5,
                                      label='obstacle appearing mid-motion'))
    axes.annotate('appears', (x, y), xytext=(8, 8), textcoords='offset points', color='red')
    if len(new):
        axes.plot(new[:, 0], new[:, 1], '-', color='tab:purple', linewidth=2.2,
                  label='new path, from the stop')
    if len(executed):
        axes.plot(executed[:, 0], executed[:, 1], ':', color='black', linewidth=1.5,
                  label='executed (joint_states after the obstacle)')
    arm_at(np.asarray(trial['original'], float)[0], START_COLOR, 'arm at the start')
    if trial.get('stop') is not None:
        arm_at(trial['stop'], 'red', 'arm where it stopped')
        x, y = tip(trial['stop'])[0]
        axes.annotate('stop', (x, y), xytext=(-30, 8), textcoords='offset points', color='red')
    if len(trial['new']):
        arm_at(np.asarray(trial['new'], float)[-1], 'tab:brown', 'arm at the goal')
    axes.set_aspect('equal')
    reach = arm.outer_radius * 1.08
    axes.set_xlim(-reach, reach)
    axes.set_ylim(-0.3, reach)
    axes.set_xlabel('x (m)')
    axes.set_ylabel('y (m)')
    axes.legend(loc='upper left', bbox_to_anchor=(1.01, 1.0), fontsize='small')
    axes.set_title('replanning while the arm moves (world space)', fontsize='medium')
    return figure


def write_replanning_figure(path: str | Path, trial: dict[str, Any], obstacles: Any,
                            clearance: float) -> Path:
    """Draw :func:`replanning_figure` into a PNG at ``path``; return the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    replanning_figure(trial, obstacles, clearance).savefig(path, dpi=110)
    return path
