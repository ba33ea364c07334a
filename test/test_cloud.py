"""
The point cloud's reduction (trajga_ros.robot.cloud) and the scene's merge (robot.scene).

The reduction's promise is containment: every finite point kept lies inside one of the boxes
(and inside the sphere of its cell), so a path clear of them is clear of the cloud; and the
boxes tile exactly the occupied cells. Both are checked for random clouds (hypothesis), with
points on cell faces, negative coordinates, float32 input and coarsening.
"""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
import pytest
from trajga_ros.robot import voxels
from trajga_ros.robot.cloud import (
    DEFAULT_PADDING,
    DEFAULT_RESOLUTION,
    MAX_COORDINATE,
    RADIUS_MARGIN,
    reduce_cloud,
    sphere_radius,
)
from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.robot.scene import merge_obstacles, scene_obstacles


def contained(points: np.ndarray, centers: np.ndarray, radius: float) -> np.ndarray:
    """Tell for every point whether some sphere (all of ``radius``) contains it."""
    if len(points) == 0:
        return np.zeros(0, dtype=bool)
    # The nearest centre of a point is the centre of its own cell or of a neighbour: the
    # brute-force check here stands apart from the grid arithmetic it tests.
    distances = np.linalg.norm(points[:, None, :] - centers[None, :, :], axis=2)
    return distances.min(axis=1) <= radius


def in_boxes(points: np.ndarray, obstacles: Obstacles) -> np.ndarray:
    """Tell for every point whether some (axis-aligned) box of ``obstacles`` contains it."""
    if len(points) == 0:
        return np.zeros(0, dtype=bool)
    offset = np.abs(points[:, None, :] - obstacles.box_centers[None, :, :])
    return np.any(np.all(offset <= obstacles.box_half_sizes[None, :, :], axis=2), axis=1)


def check_tiling(cells: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> None:
    """Check that the boxes cover every cell once and nothing else."""
    covered = [tuple(c) for low, up in zip(lower, upper)
               for c in np.stack(np.meshgrid(*[np.arange(a, b + 1) for a, b in zip(low, up)],
                                             indexing='ij'), axis=-1).reshape(-1, 3)]
    assert len(covered) == len(set(covered)) == len(cells)
    assert set(covered) == {tuple(c) for c in cells}


def random_cloud(seed: int, n: int, spread: float, dtype: type) -> np.ndarray:
    rng = np.random.default_rng(seed)
    points = rng.normal(0.0, spread, (n, 3)) + rng.uniform(-3.0, 3.0, 3)
    # Points exactly on cell faces and corners, where floor() decides.
    points[: n // 4] = np.round(points[: n // 4] / 0.05) * 0.05
    return points.astype(dtype)


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(0, 400),
       resolution=st.sampled_from([0.01, 0.05, 0.1, 0.37]),
       spread=st.sampled_from([0.01, 0.3, 2.0]),
       max_boxes=st.sampled_from([8, 9, 64, 4096]),
       dtype=st.sampled_from([np.float32, np.float64]))
def test_every_kept_point_lies_in_a_box_and_a_sphere(seed: int, n: int, resolution: float,
                                                     spread: float, max_boxes: int,
                                                     dtype: type) -> None:
    points = random_cloud(seed, n, spread, dtype)
    reduced = reduce_cloud(points, resolution, max_boxes=max_boxes)
    assert reduced.kept == n and reduced.dropped == 0
    assert (1 if n else 0) <= reduced.count <= min(len(reduced.cells), max_boxes)
    # The edge is the one asked for times a power of two; the radius its half diagonal.
    ratio = reduced.resolution / resolution
    assert ratio >= 1.0 and math.log2(ratio) == int(math.log2(ratio))
    assert reduced.radius == pytest.approx(reduced.resolution * math.sqrt(3.0) / 2.0,
                                           abs=2 * RADIUS_MARGIN)
    spheres = reduced.spheres()
    assert np.all(contained(points.astype(float), spheres.sphere_centers, reduced.radius))
    assert np.all(in_boxes(points.astype(float), reduced.obstacles()))
    # Each box lies within its cells and reaches at most the padding beyond its points.
    h = reduced.resolution
    assert np.all(reduced.box_min >= reduced.box_lower * h - 1e-12)
    assert np.all(reduced.box_max <= (reduced.box_upper + 1) * h + 1e-12)
    if n:
        assert np.all(reduced.box_max - reduced.box_min
                      <= (reduced.box_upper - reduced.box_lower + 1) * h + 1e-12)
    # Every cell holds a point (nothing is invented), and the boxes tile the cells.
    cells = np.floor(points.astype(float) / reduced.resolution).astype(np.int64)
    assert {tuple(c) for c in cells} == {tuple(c) for c in reduced.cells}
    check_tiling(reduced.cells, reduced.box_lower, reduced.box_upper)


@settings(max_examples=100, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), fill=st.sampled_from([0.1, 0.5, 0.9, 1.0]))
def test_merged_boxes_tile_the_cells(seed: int, fill: float) -> None:
    rng = np.random.default_rng(seed)
    grid = np.stack(np.meshgrid(*[np.arange(-3, 4)] * 3, indexing='ij'), axis=-1).reshape(-1, 3)
    cells = grid[rng.random(len(grid)) < fill]
    low = cells * 0.1 + rng.uniform(0.0, 0.05, cells.shape)
    high = low + 0.05
    boxes, bounds, cell_box = voxels.merge_boxes(cells, low, high)
    check_tiling(cells, boxes[:, :3], boxes[:, 3:])
    # Each cell's box holds the cell and its bounds.
    assert np.all((boxes[cell_box, :3] <= cells) & (cells <= boxes[cell_box, 3:]))
    assert np.all(bounds[cell_box, :3] <= low) and np.all(bounds[cell_box, 3:] >= high)
    if fill == 1.0:
        assert len(boxes) == 1


def test_each_point_lies_in_its_own_cell_sphere_within_the_margin() -> None:
    # A point in a cell's far corner is at the half diagonal from the centre: the radius.
    h = 0.04
    corner = np.array([[h * (1 - 1e-12), h * (1 - 1e-12), h * (1 - 1e-12)], [0.0, 0.0, 0.0]])
    reduced = reduce_cloud(corner, h)
    assert reduced.count == 1
    assert np.linalg.norm(corner - reduced.spheres().sphere_centers[0], axis=1).max() \
        <= reduced.radius
    assert reduced.radius == pytest.approx(sphere_radius(h))


def test_non_finite_points_are_dropped_and_counted() -> None:
    points = np.array([[0.1, 0.2, 0.3], [np.nan, 0.0, 0.0], [0.0, np.inf, 0.0],
                       [0.0, 0.0, -np.inf], [1.0, 1.0, 1.0]], dtype=np.float32)
    reduced = reduce_cloud(points, 0.1)
    assert (reduced.kept, reduced.dropped, reduced.count) == (2, 3, 2)
    assert np.all(in_boxes(points[[0, 4]].astype(float), reduced.obstacles()))


def test_only_nan_gives_no_boxes() -> None:
    reduced = reduce_cloud(np.full((10, 3), np.nan))
    assert reduced.count == 0 and reduced.dropped == 10
    assert reduced.obstacles().count == 0


def test_a_noisy_static_scene_keeps_its_boxes() -> None:
    rng = np.random.default_rng(3)
    # A wall at x = 0.62, in the middle of its cells (0.60 .. 0.64): sensor noise of 2 mm.
    wall = np.stack([np.full(5000, 0.62), rng.uniform(-0.5, 0.5, 5000),
                     rng.uniform(0.0, 1.0, 5000)], axis=1)
    first = reduce_cloud(wall + rng.normal(0.0, 0.002, wall.shape) * [1, 0, 0])
    assert first.resolution == DEFAULT_RESOLUTION and first.padding == DEFAULT_PADDING
    # The wall's box is about its points, not its cells: 2 mm noise and the padding.
    thickness = first.box_max[:, 0] - first.box_min[:, 0]
    assert np.all(thickness <= 2 * DEFAULT_PADDING + 0.02)
    second = reduce_cloud(wall + rng.normal(0.0, 0.002, wall.shape) * [1, 0, 0],
                          previous=first)
    assert second.same_as(first) and not second.same_as(None)
    assert not reduce_cloud(wall + rng.normal(0.0, 0.002, wall.shape) * [1, 0, 0]).same_as(
        first)  # fresh bounds differ: only the previous reduction keeps them
    moved = reduce_cloud(wall + [0.1, 0.0, 0.0], previous=first)
    assert not moved.same_as(first)


def test_coarsening_doubles_the_edge_until_the_cap_holds() -> None:
    rng = np.random.default_rng(4)
    points = rng.uniform(-1.0, 1.0, (20000, 3))
    fine = reduce_cloud(points, 0.05, max_boxes=10**6)
    capped = reduce_cloud(points, 0.05, max_boxes=500)
    assert fine.resolution == 0.05 and fine.count > 500
    assert capped.count <= 500 and capped.resolution in (0.1, 0.2, 0.4, 0.8)
    # One level finer would have been above the cap.
    finer = reduce_cloud(points, capped.resolution / 2, max_boxes=10**6)
    assert finer.count > 500
    # The coarse cells are exactly the parents of the fine ones.
    assert np.array_equal(capped.cells,
                          reduce_cloud(points, capped.resolution, max_boxes=10**6).cells)
    assert np.array_equal(capped.source_cells, fine.cells)


def test_the_previous_reduction_is_reused_for_the_same_cells() -> None:
    rng = np.random.default_rng(6)
    points = rng.uniform(0.01, 0.39, (3000, 3))  # well inside the cells of 0.1 m
    first = reduce_cloud(points, 0.1)
    again = reduce_cloud(points + rng.normal(0.0, 0.001, points.shape), 0.1, previous=first)
    assert again.same_as(first) and again.box_lower is first.box_lower
    other = reduce_cloud(points + 0.5, 0.1, previous=first)
    assert not other.same_as(first)
    # A different cap is a different reduction, even with the same cells.
    capped = reduce_cloud(points, 0.1, max_boxes=8, previous=first)
    assert capped.max_boxes == 8 and capped.box_lower is not first.box_lower


def test_a_region_drops_the_points_outside_it() -> None:
    points = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 2.0], [3.0, 0.0, 0.0]])
    reduced = reduce_cloud(points, 0.1, region=([0.0, 0.0, 0.0], 1.0))
    assert (reduced.kept, reduced.outside, reduced.count) == (1, 2, 1)
    assert in_boxes(points[:1], reduced.obstacles()).all()


def test_a_sparse_cloud_far_apart_is_sorted_not_marked_densely() -> None:
    # Two points 100 m apart at 1 cm: a dense grid would have 10^12 cells.
    points = np.array([[-50.0, -50.0, -50.0], [50.0, 50.0, 50.0], [50.0, 50.0, 50.001]])
    reduced = reduce_cloud(points, 0.01)
    assert reduced.count == 2
    assert in_boxes(points, reduced.obstacles()).all()


@pytest.mark.parametrize('points, resolution, kwargs, message', [
    (np.zeros((3, 2)), 0.1, {}, 'shape'),
    (np.zeros((3, 3)), 0.0, {}, 'resolution'),
    (np.zeros((3, 3)), float('nan'), {}, 'resolution'),
    (np.zeros((3, 3)), 0.1, {'max_boxes': 7}, 'max_boxes'),
    (np.zeros((3, 3)), 0.1, {'padding': -0.1}, 'padding'),
    (np.zeros((3, 3)), 0.1, {'region': ([0, 0, 0], -1.0)}, 'region'),
    (np.array([[2 * MAX_COORDINATE, 0.0, 0.0]]), 0.1, {}, 'beyond'),
])
def test_bad_input_is_refused_with_a_reason(points: np.ndarray, resolution: float,
                                            kwargs: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        reduce_cloud(points, resolution, **kwargs)


def test_a_300k_point_wall_becomes_a_few_boxes() -> None:
    rng = np.random.default_rng(5)
    n = 300_000
    # A wall 3 mm thick in the middle of its cells (0.60 .. 0.64 m), 2 m x 1.5 m.
    cloud = np.stack([0.62 + 0.003 * rng.standard_normal(n), rng.uniform(-1.01, 0.99, n),
                      rng.uniform(0.01, 1.49, n)], axis=1).astype(np.float32)
    reduced = reduce_cloud(cloud)
    assert reduced.kept == n and reduced.resolution == DEFAULT_RESOLUTION
    assert len(reduced.cells) > 1000 and reduced.count <= 4
    obstacles = reduced.obstacles()
    assert obstacles.box_centers.shape == (reduced.count, 3) and obstacles.count == reduced.count
    assert np.all(in_boxes(cloud[::97].astype(float), obstacles))


def box(center: list[float]) -> Obstacles:
    return Obstacles(box_centers=np.array([center]), box_half_sizes=np.full((1, 3), 0.1),
                     box_rotations=np.eye(3)[None])


def test_merge_concatenates_every_kind_in_order() -> None:
    a = Obstacles(points=np.array([[1.0, 0.0, 0.0]]), sphere_centers=np.zeros((1, 3)),
                  sphere_radii=np.array([0.2]))
    b = Obstacles(cylinder_centers=np.ones((2, 3)), cylinder_radii=np.array([0.1, 0.2]),
                  cylinder_half_lengths=np.array([0.3, 0.4]),
                  cylinder_rotations=np.stack([np.eye(3)] * 2))
    merged = merge_obstacles([a, box([0.5, 0.5, 0.5]), b, box([1.0, 0.0, 0.0])])
    assert merged.count == 1 + 1 + 2 + 2
    assert merged.box_centers.tolist() == [[0.5, 0.5, 0.5], [1.0, 0.0, 0.0]]
    assert merged.cylinder_half_lengths.tolist() == [0.3, 0.4]
    assert merge_obstacles([]).count == 0
    assert merge_obstacles([]).box_rotations.shape == (0, 3, 3)


def test_scene_puts_objects_in_id_order_then_cloud_then_extra() -> None:
    cloud = reduce_cloud(np.array([[0.01, 0.01, 0.01]]), 0.1)
    extra = Obstacles(points=np.array([[9.0, 9.0, 9.0]]))
    scene = scene_obstacles({'b': box([2.0, 0, 0]), 'a': box([1.0, 0, 0])}, cloud, [extra])
    np.testing.assert_allclose(scene.box_centers, [[1.0, 0, 0], [2.0, 0, 0], [0.01, 0.01, 0.01]])
    assert scene.points.tolist() == [[9.0, 9.0, 9.0]]
    assert scene_obstacles({}).count == 0


@pytest.mark.parametrize('robot_name', ['tiny', 'panda'])
def test_the_reach_bounds_the_covering_at_any_configuration(robot_name: str) -> None:
    from trajga_ros.io.paths import config_path
    from trajga_ros.robot.chain.reach import reach_region
    from trajga_ros.robot.chain.robot import ChainRobot
    if robot_name == 'panda':
        robots = config_path('robots', 'panda')
        robot = ChainRobot.from_urdf(str(robots / 'panda.urdf'), 'panda_link0', 'panda_hand',
                                     fixed_joints={'panda_finger_joint1': 0.04,
                                                   'panda_finger_joint2': 0.04},
                                     compiled=False)
    else:
        robot = ChainRobot.from_urdf(TINY, 'base', 'b', compiled=False)
    centre, radius = reach_region(robot, margin=0.05)
    rng = np.random.default_rng(7)
    limits = robot.joint_limits
    q = rng.uniform(limits[:, 0], limits[:, 1], (500, robot.dof))
    centers, radii, _ = robot.covering(q)
    farthest = np.linalg.norm(centers - centre, axis=-1) + radii
    assert farthest.max() <= radius - 0.05
    # Not a vacuous bound: within a factor of two of what the samples reach.
    assert radius - 0.05 <= 2.0 * farthest.max()


#: Two revolute joints, a box link and a prismatic-free chain: a covering in milliseconds.
TINY = """<robot name="tiny">
  <link name="base"/>
  <link name="a"><collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="b"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="a"/>
    <origin xyz="0.1 0 0.2"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" velocity="1"/></joint>
</robot>"""
