"""
``python -m benchmarks.cloud_plan SCENARIO.yaml``: a chain plan with a 300,000-point cloud.

The chain is planned ``--seeds`` times (the same seeds each time) among

- **solids**: the scenario's own obstacles;
- **solids + room**: those and the cloud of :mod:`benchmarks.cloud`'s room (wall, floor, table)
  mirrored behind the robot, reduced (:func:`trajga_ros.robot.cloud.reduce_cloud`): what a
  cloud costs a plan it does not block (issue 19's target: within twice the time without);
- **seen**: the scenario's boxes and cylinders sampled on their surfaces instead (``--points``
  points with ``--noise`` m of noise, as a depth camera seeing every face), reduced: a solid
  grows by the padding and noise, a tilted face by up to one cell (its staircase), so a goal
  that touches an obstacle (MotionBenchMaker's grasps) becomes GOAL_IN_COLLISION.

It prints each outcome and plan time and the medians. No ROS graph.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time

import numpy as np
from trajga_ros.cli.plan_chain import chain_config, chain_problem, load_robot
from trajga_ros.io.chain_scenario import load_any_scenario
from trajga_ros.planning.joint_space import plan
from trajga_ros.robot.cloud import DEFAULT_MAX_BOXES, DEFAULT_RESOLUTION, reduce_cloud
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.robot.scene import merge_obstacles

from benchmarks.cloud import synthetic_points


def surface_points(obstacles: Obstacles, n: int, noise: float,
                   rng: np.random.Generator) -> np.ndarray:
    """Sample ``(n, 3)`` points (m) uniformly by area on the boxes' faces and cylinders' sides."""
    half, radius = obstacles.box_half_sizes, obstacles.cylinder_radii
    length = obstacles.cylinder_half_lengths
    # Face areas: the pair of faces normal to axis a has area 2 * (2 h_b)(2 h_c) each.
    box_faces = np.stack([8 * half[:, 1] * half[:, 2], 8 * half[:, 0] * half[:, 2],
                          8 * half[:, 0] * half[:, 1]], axis=1).reshape(-1)
    areas = np.concatenate([box_faces, 4 * np.pi * radius * length])
    pick = rng.choice(len(areas), n, p=areas / areas.sum())
    u, v = rng.uniform(-1.0, 1.0, n), rng.uniform(-1.0, 1.0, n)
    side = np.where(rng.random(n) < 0.5, -1.0, 1.0)
    points = np.empty((n, 3))
    is_box = pick < len(box_faces)
    b, axis = np.divmod(pick[is_box], 3)
    local = np.stack([u[is_box], v[is_box], side[is_box]], axis=1)
    # Put the +-1 coordinate on the face's axis, u and v on the other two.
    order = np.array([[2, 0, 1], [0, 2, 1], [0, 1, 2]])[axis]
    local = np.take_along_axis(local, order, axis=1) * half[b]
    points[is_box] = np.einsum('nij,nj->ni', obstacles.box_rotations[b], local) \
        + obstacles.box_centers[b]
    c = pick[~is_box] - len(box_faces)
    angle = np.pi * u[~is_box]
    local = np.stack([radius[c] * np.cos(angle), radius[c] * np.sin(angle),
                      length[c] * v[~is_box]], axis=1)
    points[~is_box] = np.einsum('nij,nj->ni', obstacles.cylinder_rotations[c], local) \
        + obstacles.cylinder_centers[c]
    return points + rng.normal(0.0, noise, points.shape)


def main(argv: list[str] | None = None) -> int:
    """Print the comparison (see the module docstring); exit status 0."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('scenario', help='a chain scenario file (robot: ...)')
    parser.add_argument('--points', type=int, default=300_000)
    parser.add_argument('--noise', type=float, default=0.003, help='sensor noise (m)')
    parser.add_argument('--resolution', type=float, default=DEFAULT_RESOLUTION)
    parser.add_argument('--max-boxes', type=int, default=DEFAULT_MAX_BOXES)
    parser.add_argument('--seeds', type=int, default=3)
    args = parser.parse_args(argv)
    scenario = load_any_scenario(args.scenario)
    robot = load_robot(scenario)
    solids = chain_problem(scenario, robot)
    rng = np.random.default_rng(0)
    points = surface_points(solids.obstacles, args.points, args.noise, rng)
    times = []
    for _ in range(5):  # the first call pays numpy's first allocations: the median of five
        start = time.perf_counter()
        cloud = reduce_cloud(points, args.resolution, max_boxes=args.max_boxes)
        times.append(time.perf_counter() - start)
    reduce_ms = 1e3 * statistics.median(times)
    seen = dataclasses.replace(solids, obstacles=cloud.obstacles())
    room = synthetic_points(rng, args.points)
    room[:, 0] = -room[:, 0] - 0.4  # the wall 1.6 m behind the base, the table behind it
    room_cloud = reduce_cloud(room, args.resolution, max_boxes=args.max_boxes)
    with_room = dataclasses.replace(solids, obstacles=merge_obstacles(
        [solids.obstacles, room_cloud.obstacles()]))
    print(f'{scenario.name}: {solids.obstacles.count} solids; seen as a cloud of {args.points} '
          f'points -> {len(cloud.cells)} cells -> {cloud.count} boxes (edge '
          f'{cloud.resolution:g} m, {reduce_ms:.0f} ms); the room behind: {room_cloud.count} '
          f'boxes')
    for name, problem in (('solids', solids), ('solids + room', with_room), ('seen', seen)):
        times, lines = [], []
        for seed in range(1, args.seeds + 1):
            result = plan(problem, chain_config(scenario, 'default', seed=seed))
            times.append(result.plan_time_s)
            lines.append(f'{result.outcome.name} {result.plan_time_s:.2f} s')
        print(f'  {name:13s} median {statistics.median(times):.2f} s: {", ".join(lines)}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
