"""
A picture of one plan (``trajga plan --plot``): the world-space path and the joint angles.

One image with two panels, lighter than the paper's figures (:mod:`trajga_ros.viz.figures`).
matplotlib is loaded by :mod:`trajga_ros.viz.mpl` when the plot is drawn. Angles are shown in
degrees, lengths in metres.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from trajga_ros.io.scenario import Scenario
from trajga_ros.io.serialize import cost_text
from trajga_ros.planning import PlanResult
from trajga_ros.viz.common import DPI
from trajga_ros.viz.mpl import require_matplotlib

#: Size (inches) and resolution (dots per inch) of the image.
SIZE = (11.0, 5.0)


def plot_plan(scenario: Scenario, result: PlanResult, path: str | Path) -> Path:
    """
    Draw a plan and save it as an image (the format follows the file name, e.g. ``.png``).

    Left: the workspace with the reachable annulus, the obstacles (and their clearance), the
    start, the target, the interior points and the end-effector path, with the arm drawn at
    the start and at the target. Right: both joint angles (deg) against time (s), or against
    the step index when the plan has no trajectory.

    :param scenario: the scenario planned.
    :param result: its result (an infeasible one shows the scene only).
    :param path: the image file to write.
    :return: the path written.
    :raises PlottingUnavailable: when matplotlib cannot be imported.
    :raises OSError: when the file cannot be written.
    """
    mpl = require_matplotlib()
    circle = mpl.patches.Circle
    problem = scenario.problem
    arm = problem.arm
    figure = mpl.figure(SIZE)
    world, joints = figure.subplots(1, 2)

    for radius, label in ((arm.outer_radius, 'reach'), (arm.inner_radius, None)):
        if radius > 0.0:
            world.add_patch(circle((0.0, 0.0), radius, fill=False, linestyle='--',
                                   color='0.6', label=label))
    obstacles = problem.scene.obstacles
    if len(obstacles):
        world.plot(obstacles[:, 0], obstacles[:, 1], 'kx', markersize=8, label='obstacles')
    if problem.scene.clearance > 0.0:
        for point in obstacles:
            world.add_patch(circle(tuple(point), problem.scene.clearance, color='0.3',
                                   alpha=0.25))
    if len(result.joint_path):
        ends = ((result.joint_path[0], 'tab:green'), (result.joint_path[-1], 'tab:red'))
        for q, color in ends:
            joints_xy = arm.joint_positions(q)
            world.plot(joints_xy[:, 0], joints_xy[:, 1], '-o', color=color, alpha=0.4,
                       linewidth=3, markersize=4)
        world.plot(result.ee_path[:, 0], result.ee_path[:, 1], '-', color='tab:blue',
                   label='end-effector path')
    if len(result.interior_points):
        world.plot(result.interior_points[:, 0], result.interior_points[:, 1], 's',
                   color='tab:orange', label='interior points')
    world.plot(*problem.start, 'o', color='tab:green', label='start')
    world.plot(*problem.target, '*', color='tab:red', markersize=12, label='target')
    world.plot(0.0, 0.0, 'k+', markersize=10)
    world.set_aspect('equal')
    world.set_xlabel('x (m)')
    world.set_ylabel('y (m)')
    world.set_title('workspace')
    world.legend(loc='lower left', fontsize='small')

    trajectory = result.trajectory
    if trajectory is not None:
        time, angles, xlabel = trajectory.t, trajectory.q, 'time (s)'
    else:
        time, angles, xlabel = np.arange(len(result.joint_path)), result.joint_path, 'step'
    if len(angles):
        for j in range(angles.shape[1]):
            joints.plot(time, np.degrees(angles[:, j]), label=f'theta{j + 1}')
        joints.legend(loc='best', fontsize='small')
    joints.set_xlabel(xlabel)
    joints.set_ylabel('joint angle (deg)')
    joints.set_title('joint angles')
    joints.grid(True, alpha=0.3)

    figure.suptitle(f'{scenario.name}: {result.outcome.value}, {cost_text(result)}')
    path = Path(path)
    figure.savefig(path, dpi=DPI)
    return path
