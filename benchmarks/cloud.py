"""
``python -m benchmarks.cloud``: what a 300,000-point cloud costs the planner node per message.

A synthetic depth-camera cloud in the planning frame (organised, 640 x 469 = 300,160 points,
``point_step`` 32 with an ``rgb`` field and padding, about 5 % NaN pixels without a return): a
wall, a floor and a table in front of the arm, with 3 mm of sensor noise. Medians of ``--runs``
runs of:

- **deserialise**: rclpy's ``deserialize_message`` of the CDR bytes (what a subscription that
  is not raw pays before its callback), against
  :func:`trajga_ros.ros.messages.cloud_cdr.read_point_cloud` (what the raw one pays);
- **convert**: :func:`trajga_ros.ros.messages.scene.point_cloud_points` (x, y, z to float64, NaN
  dropped);
- **reduce**: :func:`trajga_ros.robot.cloud.reduce_cloud` at ``--resolution``, the cells merged
  into boxes; and the same points with their previous reduction given (the cells are compared
  and the boxes reused: what a static scene costs while its cells do not change);
- **callback**: :meth:`SceneInputs.set_serialized_cloud` on the CDR bytes (read + convert +
  reduce + the comparison with the previous cloud) alternating between two noise samples of the
  static scene, and its share of one core at 10 Hz.

With ``--robot panda`` also the planner's side: the Panda's clearance of 2,000 random
configurations (the compiled kernels, warm) without and with the cloud's boxes, i.e. what
the cloud's boxes add to every collision check of a plan. No ROS graph is joined
(serialisation only).
"""

from __future__ import annotations

import argparse
import array
import statistics
import time
from typing import Callable

import numpy as np
from trajga_ros.ros.support.processes import isolate_ros_graph

WIDTH, HEIGHT = 640, 469


def synthetic_points(rng: np.random.Generator, n: int) -> np.ndarray:
    """Sample a wall (x = 1.22 m), a floor (z = -0.05 m), a table top (z = 0.42 m), (n, 3) m."""
    kind = rng.integers(0, 3, n)
    u, v = rng.uniform(0.0, 1.0, n), rng.uniform(0.0, 1.0, n)
    points = np.empty((n, 3))
    wall, floor, table = kind == 0, kind == 1, kind == 2
    points[wall] = np.stack([np.full(wall.sum(), 1.22), -1.5 + 3.0 * u[wall],
                             -0.05 + 2.0 * v[wall]], axis=1)
    points[floor] = np.stack([-0.5 + 1.7 * u[floor], -1.5 + 3.0 * v[floor],
                              np.full(floor.sum(), -0.05)], axis=1)
    points[table] = np.stack([0.5 + 0.6 * u[table], -0.6 + 1.2 * v[table],
                              np.full(table.sum(), 0.42)], axis=1)
    points += rng.normal(0.0, 0.003, points.shape)
    points[rng.random(n) < 0.05] = np.nan
    return points


def cloud_message(points: np.ndarray):  # -> sensor_msgs.msg.PointCloud2
    """Pack ``(HEIGHT * WIDTH, 3)`` points as an organised cloud with rgb and padding."""
    from sensor_msgs.msg import PointCloud2, PointField
    layout = np.dtype({'names': ['x', 'y', 'z', 'rgb'], 'formats': ['<f4'] * 4,
                       'offsets': [0, 4, 8, 16], 'itemsize': 32})
    records = np.zeros(len(points), dtype=layout)
    for column, name in enumerate('xyz'):
        records[name] = points[:, column]
    msg = PointCloud2(height=HEIGHT, width=WIDTH, point_step=32, row_step=32 * WIDTH,
                      is_bigendian=False, is_dense=False)
    msg.header.frame_id = 'panda_link0'
    msg.fields = [PointField(name=name, offset=offset, datatype=PointField.FLOAT32, count=1)
                  for name, offset in (('x', 0), ('y', 4), ('z', 8), ('rgb', 16))]
    msg.data = array.array('B', records.tobytes())
    return msg


def median_ms(run: Callable[[], object], runs: int) -> float:
    """Return the median wall time (ms) of ``runs`` calls of ``run``."""
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def panda_clearance(cloud, runs: int) -> tuple[float, float, int]:
    """Median ms of the Panda's clearance of 2,000 configurations without and with ``cloud``."""
    from trajga_ros.io.paths import config_path
    from trajga_ros.robot.chain.robot import ChainRobot
    from trajga_ros.robot.obstacles import Obstacles
    robots = config_path('robots', 'panda')
    robot = ChainRobot.from_urdf(str(robots / 'panda.urdf'), 'panda_link0', 'panda_hand',
                                 fixed_joints={'panda_finger_joint1': 0.04,
                                               'panda_finger_joint2': 0.04},
                                 srdf=str(robots / 'panda.srdf'))
    rng = np.random.default_rng(0)
    low, high = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    q = rng.uniform(low, high, (2000, robot.dof))
    scene = Obstacles(box_centers=np.array([[0.5, 0.0, 0.2]]),
                      box_half_sizes=np.array([[0.1, 0.3, 0.2]]), box_rotations=np.eye(3)[None])
    from trajga_ros.robot.scene import merge_obstacles
    with_cloud = merge_obstacles([scene, cloud])
    robot.clearance(q, scene), robot.clearance(q, with_cloud)  # compile, pack
    return (median_ms(lambda: robot.clearance(q, scene), runs),
            median_ms(lambda: robot.clearance(q, with_cloud), runs), robot.spheres.radii.size)


def main(argv: list[str] | None = None) -> int:
    """Print the figures (see the module docstring); exit status 0."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    parser.add_argument('--runs', type=int, default=15, help='runs per figure (median)')
    parser.add_argument('--resolution', type=float, default=None,
                        help="voxel edge (m), default the reduction's")
    parser.add_argument('--robot', choices=['panda'], default=None,
                        help="also time the robot's clearance without and with the cloud")
    args = parser.parse_args(argv)
    isolate_ros_graph()
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import PointCloud2
    from trajga_ros.robot.cloud import DEFAULT_RESOLUTION, reduce_cloud
    from trajga_ros.ros.messages.cloud_cdr import read_point_cloud
    from trajga_ros.ros.messages.scene import point_cloud_points
    from trajga_ros.ros.requests.scene_inputs import SceneInputs

    resolution = DEFAULT_RESOLUTION if args.resolution is None else args.resolution
    rng = np.random.default_rng(1)
    msg = cloud_message(synthetic_points(rng, WIDTH * HEIGHT))
    other = cloud_message(synthetic_points(rng, WIDTH * HEIGHT))  # another noise sample
    cdr = serialize_message(msg)
    read = point_cloud_points(msg, 'panda_link0')
    reduced = reduce_cloud(read.points, resolution)
    other_points = point_cloud_points(other, 'panda_link0').points
    same = reduce_cloud(other_points, resolution, previous=reduced).same_as(reduced)
    inputs = SceneInputs(lambda: 'panda_link0', resolution=resolution)
    messages = [cdr, serialize_message(other)]
    flip = iter(range(10**9))

    figures = {
        'deserialise (rclpy)': median_ms(lambda: deserialize_message(cdr, PointCloud2),
                                         args.runs),
        'read in place (raw subscription)': median_ms(lambda: read_point_cloud(cdr), args.runs),
        'convert': median_ms(lambda: point_cloud_points(msg, 'panda_link0'), args.runs),
        'reduce (cells merged into boxes)': median_ms(
            lambda: reduce_cloud(read.points, resolution), args.runs),
        "reduce (the previous cloud's cells again)": median_ms(
            lambda: reduce_cloud(read.points, resolution, previous=reduced), args.runs),
        'callback (read + convert + reduce + compare)': median_ms(
            lambda: inputs.set_serialized_cloud(messages[next(flip) % 2]), args.runs),
    }
    print(f'cloud: {WIDTH} x {HEIGHT} = {WIDTH * HEIGHT} points, {len(cdr) / 1e6:.1f} MB, '
          f'{read.dropped} NaN; reduced at {resolution:g} m to {len(reduced.cells)} cells, '
          f'{reduced.count} boxes (edge {reduced.resolution:g} m); another noise sample '
          f'{"keeps the boxes" if same else "changes the boxes (cells at the table edges flip)"}')
    for name, value in figures.items():
        print(f'  {name:46s} {value:7.2f} ms (median of {args.runs})')
    callback = figures['callback (read + convert + reduce + compare)']
    print(f'  at 10 Hz the callback takes {callback * 10 / 10:.1f} % of one core')
    if args.robot == 'panda':
        alone, with_cloud, covering = panda_clearance(reduced.obstacles(), args.runs)
        print(f'panda ({covering} covering spheres), clearance of 2000 configurations: '
              f"{alone:.2f} ms with one box, {with_cloud:.2f} ms with the cloud's "
              f'{reduced.count} boxes too ({with_cloud / alone:.1f} x)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
