"""
A picture of a chain's plan (``trajga plan CHAIN.yaml --plot``, ``trajga plot CHAIN.yaml``).

Three panels: the scene in 3-D (boxes, cylinders and spheres as wireframes, points as crosses,
in ``base_link``) with the tip's path and the robot's sphere covering at the start, half-way and
at the target; the joint positions over time; the joint velocities over time. Angles are shown
in degrees, lengths in metres, times in seconds. matplotlib is loaded by
:mod:`trajga_ros.viz.mpl` when the plot is drawn.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from trajga_ros.io.chain_scenario import ChainScenario
from trajga_ros.io.serialize import cost_text
from trajga_ros.planning import PlanResult
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.viz.mpl import require_matplotlib

#: Size (inches) and resolution (dots per inch) of the image.
SIZE = (16.0, 6.0)
DPI = 110
#: Colours of the covering at the start, half-way and the target.
POSE_COLOURS = ('tab:green', 'tab:blue', 'tab:red')


def box_edges(center: np.ndarray, half: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """Return a box's 12 edges as ``(12, 2, 3)`` segments (m)."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    corners = center + (signs * half) @ rotation.T
    pairs = [(a, b) for a in range(8) for b in range(a + 1, 8)
             if np.count_nonzero(signs[a] != signs[b]) == 1]
    return np.array([[corners[a], corners[b]] for a, b in pairs])


def cylinder_lines(center: np.ndarray, radius: float, half: float, rotation: np.ndarray,
                   sides: int = 16) -> list[np.ndarray]:
    """Return a cylinder's two rims and four sides as polylines (m); its axis is local z."""
    angle = np.linspace(0.0, 2.0 * np.pi, sides + 1)
    rim = np.column_stack([radius * np.cos(angle), radius * np.sin(angle), np.zeros_like(angle)])
    lines = [center + (rim + [0.0, 0.0, z]) @ rotation.T for z in (-half, half)]
    for k in range(0, sides, sides // 4):
        lines.append(np.array([lines[0][k], lines[1][k]]))
    return lines


def sphere_surface(center: np.ndarray, radius: float,
                   resolution: int = 7) -> tuple[np.ndarray, ...]:
    """Return the ``(x, y, z)`` grids of a sphere's surface (m) for ``plot_surface``."""
    u, v = np.meshgrid(np.linspace(0, 2 * np.pi, resolution),
                       np.linspace(0, np.pi, max(3, resolution // 2 + 1)))
    return (center[0] + radius * np.cos(u) * np.sin(v),
            center[1] + radius * np.sin(u) * np.sin(v), center[2] + radius * np.cos(v))


def sphere_quads(centers: np.ndarray, radii: np.ndarray, resolution: int = 6) -> np.ndarray:
    """Return the quadrilaterals ``(q, 4, 3)`` (m) of low-resolution spheres, all in one array."""
    u = np.linspace(0, 2 * np.pi, resolution + 1)
    v = np.linspace(0, np.pi, resolution // 2 + 2)
    unit = np.stack([np.cos(u)[None, :] * np.sin(v)[:, None],
                     np.sin(u)[None, :] * np.sin(v)[:, None],
                     np.cos(v)[:, None] * np.ones_like(u)[None, :]], axis=-1)
    corners = np.stack([unit[:-1, :-1], unit[:-1, 1:], unit[1:, 1:], unit[1:, :-1]], axis=2)
    corners = corners.reshape(-1, 4, 3)
    return (centers[:, None, None, :] + radii[:, None, None, None] * corners[None]).reshape(
        -1, 4, 3)


def draw_scene(axes: Any, obstacles: Obstacles) -> None:
    """Draw the obstacles on 3-D axes."""
    for center, half, rotation in zip(obstacles.box_centers, obstacles.box_half_sizes,
                                      obstacles.box_rotations):
        for edge in box_edges(center, half, rotation):
            axes.plot(*edge.T, color='0.35', linewidth=0.8)
    for center, radius, half, rotation in zip(
            obstacles.cylinder_centers, obstacles.cylinder_radii,
            obstacles.cylinder_half_lengths, obstacles.cylinder_rotations):
        for line in cylinder_lines(center, radius, half, rotation):
            axes.plot(*line.T, color='tab:brown', linewidth=0.8)
    for center, radius in zip(obstacles.sphere_centers, obstacles.sphere_radii):
        axes.plot_wireframe(*sphere_surface(center, radius, 13), color='tab:purple',
                            linewidth=0.5)
    if len(obstacles.points):
        axes.scatter(*obstacles.points.T, marker='x', color='k', s=25, label='points')


def covering_spheres(robot: Any, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Return the robot's covering spheres at ``q``: centres ``(s, 3)`` and radii (m).

    ``robot.covering(q)`` gives ``(centres, radii, link index)``
    (:meth:`trajga_ros.robot.chain.robot.ChainRobot.covering`).
    """
    centers, radii, _ = robot.covering(np.asarray(q, dtype=float))
    return np.asarray(centers, float).reshape(-1, 3), np.asarray(radii, float).reshape(-1)


def plot_chain_plan(scenario: ChainScenario, robot: Any, result: PlanResult,
                    path: str | Path) -> Path:
    """
    Draw a chain's plan and save it as an image (the format follows the file name).

    :param scenario: the scenario planned.
    :param robot: its robot (for the covering at a few poses).
    :param result: the plan (an infeasible one shows the scene and the start).
    :param path: the image file to write.
    :return: the path written.
    :raises PlottingUnavailable: when matplotlib cannot be imported.
    :raises OSError: when the file cannot be written.
    """
    mpl = require_matplotlib()
    figure = mpl.figure(SIZE)
    grid = figure.add_gridspec(1, 3, width_ratios=(1.6, 1.0, 1.0))
    scene = figure.add_subplot(grid[0], projection='3d')
    positions, velocities = figure.add_subplot(grid[1]), figure.add_subplot(grid[2])
    draw_scene(scene, scenario.obstacles)
    path_q = result.joint_path if len(result.joint_path) else scenario.start[None, :]
    poses = [path_q[0], path_q[len(path_q) // 2], path_q[-1]] if len(path_q) > 2 \
        else [path_q[0], path_q[-1]]
    names = ('start', 'half-way', 'target') if len(poses) == 3 else ('start', 'target')
    colours = POSE_COLOURS if len(poses) == 3 else (POSE_COLOURS[0], POSE_COLOURS[2])
    everything = [np.zeros((1, 3))]
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # with matplotlib (loaded above)
    for q, colour, name in zip(poses, colours, names):
        centers, radii = covering_spheres(robot, q)
        everything.append(centers)
        scene.add_collection3d(Poly3DCollection(sphere_quads(centers, radii), facecolor=colour,
                                                alpha=0.2, linewidth=0))
        scene.plot([], [], color=colour, linewidth=6, alpha=0.4, label=f'covering at {name}')
    if len(result.ee_path):
        tip = np.asarray(result.ee_path, float)
        scene.plot(*tip.T, color='k', linewidth=1.5, label='tip path')
        everything.append(tip)
    points = np.concatenate(everything)
    middle, half = _extent(points, scenario.obstacles)
    for setter, m in zip((scene.set_xlim, scene.set_ylim, scene.set_zlim), middle):
        setter(m - half, m + half)
    scene.set_box_aspect((1, 1, 1))
    scene.set_xlabel('x (m)')
    scene.set_ylabel('y (m)')
    if _planar(points, scenario.obstacles):  # seen from above, without the z axis
        scene.view_init(elev=90, azim=-90)
        scene.set_zticks([])
    else:
        scene.set_zlabel('z (m)')
    scene.set_title(f'scene in {scenario.robot.base_link}')
    scene.legend(loc='upper left', fontsize='x-small')
    _joint_panels(positions, velocities, result, robot.joint_names)
    figure.suptitle(f'{scenario.name}: {result.outcome.value}, {cost_text(result)}')
    path = Path(path)
    figure.savefig(path, dpi=DPI)
    return path


def _extent(points: np.ndarray, obstacles: Obstacles) -> tuple[np.ndarray, float]:
    """Return the centre and half-width (m) of a cube around the robot and the obstacles."""
    every = [points, obstacles.points, obstacles.box_centers, obstacles.cylinder_centers,
             obstacles.sphere_centers]
    cloud = np.concatenate([np.asarray(p, float).reshape(-1, 3) for p in every])
    low, high = cloud.min(axis=0), cloud.max(axis=0)
    return 0.5 * (low + high), max(0.6 * float(np.max(high - low)), 0.1)


def _planar(points: np.ndarray, obstacles: Obstacles) -> bool:
    """Tell whether the robot and the obstacles all lie in the plane z = 0 (planar chain)."""
    solids = len(obstacles.box_centers) + len(obstacles.cylinder_centers) \
        + len(obstacles.sphere_centers)
    return solids == 0 and bool(np.all(np.abs(points[:, 2]) < 1e-6)) \
        and bool(np.all(np.abs(obstacles.points[:, 2]) < 1e-6))


def _joint_panels(positions: Any, velocities: Any, result: PlanResult,
                  joint_names: tuple[str, ...]) -> None:
    """Joint positions and velocities against time (against the step without a trajectory)."""
    trajectory = result.trajectory
    if trajectory is not None:
        time, q, qd, label = trajectory.t, trajectory.q, trajectory.qd, 'time (s)'
    else:
        time, q, qd, label = np.arange(len(result.joint_path)), result.joint_path, None, 'step'
    for j, name in enumerate(joint_names):
        if len(q):
            positions.plot(time, np.degrees(q[:, j]), label=name)
        if qd is not None and len(qd):
            velocities.plot(time, np.degrees(qd[:, j]), label=name)
    for axes, what in ((positions, 'joint position (deg)'), (velocities,
                                                            'joint velocity (deg/s)')):
        axes.set_xlabel(label)
        axes.set_ylabel(what)
        axes.grid(True, alpha=0.3)
        if len(joint_names) and len(q):
            axes.legend(loc='best', fontsize='x-small')
    positions.set_title('joint positions')
    velocities.set_title('joint velocities')
