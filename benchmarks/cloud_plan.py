"""
``python -m benchmarks.cloud_plan SCENARIO.yaml``: a chain plan among a scene seen as a cloud.

The scenario's boxes and cylinders are sampled on their surfaces (``--points`` points, as a
depth camera that saw every face would give them, with ``--noise`` m of noise), the cloud is
reduced (:func:`trajga_ros.robot.cloud.reduce_cloud`) and the chain is planned ``--seeds``
times among the cloud's boxes instead of the solids, and among the solids, with the same
seeds: the outcomes, the median plan times and their ratio (issue 19's target: the plan's time
with the cloud within twice that without). The cloud inflates every solid by up to one cell
edge, so a tight passage may close; that shows as an outcome, not as a time. No ROS graph.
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
    start = time.perf_counter()
    cloud = reduce_cloud(surface_points(solids.obstacles, args.points, args.noise, rng),
                         args.resolution, max_boxes=args.max_boxes)
    reduce_ms = 1e3 * (time.perf_counter() - start)
    seen = dataclasses.replace(solids, obstacles=cloud.obstacles())
    print(f'{scenario.name}: {solids.obstacles.count} solids; cloud of {args.points} points '
          f'-> {len(cloud.cells)} cells -> {cloud.count} boxes (edge {cloud.resolution:g} m, '
          f'{reduce_ms:.0f} ms)')
    for name, problem in (('solids', solids), ('cloud', seen)):
        times, lines = [], []
        for seed in range(1, args.seeds + 1):
            result = plan(problem, chain_config(scenario, 'default', seed=seed))
            times.append(result.plan_time_s)
            lines.append(f'{result.outcome.name} {result.plan_time_s:.2f} s')
        print(f'  {name:7s} median {statistics.median(times):.2f} s: {", ".join(lines)}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
