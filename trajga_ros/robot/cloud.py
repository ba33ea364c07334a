"""
A point cloud reduced to what the clearance can resolve: occupied voxels, tiled by a few boxes.

A depth camera or a lidar gives 10^5 to 10^6 points; the chain's collision check costs one
distance per covering sphere and obstacle, so the planner is handed a few boxes instead. The
grid has edge ``h`` (m) and is anchored at the planning frame's origin (cell ``c = floor(p / h)``
per axis), so that a static scene seen by a noisy sensor keeps its cells from cloud to cloud.
The occupied cells are tiled exactly by axis-aligned boxes
(:func:`trajga_ros.robot.voxels.merge_boxes`: a dense wall, floor or table top costs a handful
of boxes, not thousands of cells), and each box is shrunk to the bounding box of its points
grown by ``padding`` (never beyond its cells). Every kept point so lies in a box: a path clear
of the boxes by ``d`` is clear of the cloud by at least ``d``. A surface aligned with the axes
grows by about ``padding`` plus the sensor's noise; a tilted one by up to one cell ``h`` (the
staircase of its cells). One sphere per cell (centre ``(c + 1/2) h``, radius ``h sqrt(3) / 2``)
is offered too (:meth:`ReducedCloud.spheres`). Sizes grow by :data:`RADIUS_MARGIN` for rounding.

When the boxes are more than ``max_boxes``, the edge is doubled (``h, 2h, 4h, ...``, the coarser
cells nesting the finer ones, still anchored at the origin) until they are few enough: the
planning time stays bounded whatever the sensor sees, at the price of a coarser tiling
(:attr:`ReducedCloud.resolution` says which edge was used). An optional ball ``region`` (e.g.
the arm's reach about its base, :func:`trajga_ros.robot.chain.reach.reach_region`) drops the
points outside it first: no part of the robot can touch them. Given the previous cloud's
reduction, a cloud with the same cells whose points all lie in the previous boxes gets those
boxes back: the obstacle does not change while the sensor's noise stays within the padding.

NaN and infinite points are dropped (a depth camera marks pixels without a return that way);
a finite coordinate beyond :data:`MAX_COORDINATE` is refused (it is not a measurement).
Vectorised numpy: a 300,000-point cloud takes 5 to 20 ms (``python -m benchmarks.cloud``).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.robot import voxels
from trajga_ros.robot.obstacles import Obstacles

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Default voxel edge h (m): MoveIt's usual octomap resolution is 2.5 cm; at 4 cm a room stays
#: a few thousand cells and a few dozen boxes.
DEFAULT_RESOLUTION = 0.04
#: Default margin (m) of a box around its points: sensor noise within it changes nothing.
DEFAULT_PADDING = 0.01
#: Default cap on the boxes handed to the planner (the edge is doubled until it holds).
DEFAULT_MAX_BOXES = 128
#: Added to every half size and radius (m): covers the rounding of ``p / h`` and of the
#: centres for coordinates up to :data:`MAX_COORDINATE` (relative error 1e-16 there: 1e-12 m).
RADIUS_MARGIN = 1e-9
#: Largest coordinate (m) a cloud may hold in the planning frame.
MAX_COORDINATE = 1e4


@dataclass(frozen=True)
class ReducedCloud:
    """
    A reduced cloud: the occupied cells of a grid of edge :attr:`resolution`, and its boxes.

    :ivar cells: ``(m, 3)`` integer cells (``floor(p / resolution)``), sorted.
    :ivar resolution: the edge used (m): the one asked for, or a power-of-two multiple of it.
    :ivar box_lower: ``(b, 3)``, :ivar box_upper: ``(b, 3)`` each box's first and last cell per
        axis: the boxes tile the cells exactly.
    :ivar box_min: ``(b, 3)``, :ivar box_max: ``(b, 3)`` the obstacle boxes (m): the bounds of
        their points grown by :attr:`padding`, within their cells.
    :ivar source_cells: ``(m0, 3)`` the cells at :attr:`source_resolution` (the edge asked
        for); :ivar source_box: ``(m0,)`` the box of each; :ivar max_boxes: the cap.
    :ivar kept: points that went into the cells; :ivar dropped: NaN or infinite points;
        :ivar outside: finite points outside the region.
    """

    cells: IntArray
    resolution: float
    box_lower: IntArray
    box_upper: IntArray
    box_min: FloatArray
    box_max: FloatArray
    source_cells: IntArray
    source_box: IntArray
    source_resolution: float
    max_boxes: int
    padding: float
    kept: int = 0
    dropped: int = 0
    outside: int = 0

    @property
    def count(self) -> int:
        """How many boxes (the obstacles handed to the planner)."""
        return len(self.box_min)

    @property
    def radius(self) -> float:
        """The radius (m) of a cell's circumscribed sphere (:meth:`spheres`)."""
        return sphere_radius(self.resolution)

    def same_as(self, other: ReducedCloud | None) -> bool:
        """Tell whether ``other`` is the same obstacle (the same boxes)."""
        return (other is not None and np.array_equal(other.box_min, self.box_min)
                and np.array_equal(other.box_max, self.box_max))

    def obstacles(self) -> Obstacles:
        """Return the boxes as :class:`Obstacles` (m), axis-aligned in the planning frame."""
        return Obstacles(box_centers=(self.box_min + self.box_max) / 2.0,
                         box_half_sizes=(self.box_max - self.box_min) / 2.0 + RADIUS_MARGIN,
                         box_rotations=np.broadcast_to(np.eye(3), (self.count, 3, 3)).copy())

    def spheres(self) -> Obstacles:
        """Return one sphere per cell (centre ``(c + 1/2) h``, radius :attr:`radius`)."""
        return Obstacles(sphere_centers=(self.cells + 0.5) * self.resolution,
                         sphere_radii=np.full(len(self.cells), self.radius))


def sphere_radius(resolution: float) -> float:
    """Return the radius (m) of the sphere circumscribing a cell of edge ``resolution`` (m)."""
    return resolution * math.sqrt(3.0) / 2.0 + RADIUS_MARGIN


def _columns(points: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the x, y, z columns of ``(n, 3)`` points (views when possible), f4/f8."""
    array = np.asarray(points)
    if array.dtype not in (np.float32, np.float64):
        array = array.astype(np.float64)
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f'a point cloud must have shape (n, 3), got {array.shape}')
    return array[:, 0], array[:, 1], array[:, 2]


def _check(resolution: float, max_boxes: int, padding: float) -> None:
    if not (math.isfinite(resolution) and resolution > 0.0):
        raise ValueError(f'the cloud resolution must be a positive number (m), got {resolution}')
    if int(max_boxes) < 8:
        # A cloud about the origin keeps one cell per octant at any edge (cells -1 and 0).
        raise ValueError(f'max_boxes must be at least 8, got {max_boxes}')
    if not (math.isfinite(padding) and padding >= 0.0):
        raise ValueError(f'the cloud padding must be a number >= 0 (m), got {padding}')


def _finite(points: ArrayLike, region: tuple[ArrayLike, float] | None
            ) -> tuple[tuple[np.ndarray, ...], int, int]:
    """Return the finite columns within the region, and how many were dropped and outside."""
    x, y, z = _columns(points)
    finite = np.isfinite(x) & np.isfinite(y) & np.isfinite(z)
    dropped = len(x) - int(np.count_nonzero(finite))
    if dropped:
        x, y, z = x[finite], y[finite], z[finite]
    outside = 0
    if region is not None:
        centre, radius = np.asarray(region[0], dtype=float).reshape(3), float(region[1])
        if not (np.all(np.isfinite(centre)) and math.isfinite(radius) and radius > 0.0):
            raise ValueError(f'the cloud region must be a finite centre and a positive '
                             f'radius (m), got {centre.tolist()}, {radius}')
        squared = sum(np.subtract(column, c, dtype=np.float64) ** 2
                      for column, c in zip((x, y, z), centre))
        inside = squared <= radius * radius
        outside = len(x) - int(np.count_nonzero(inside))
        if outside:
            x, y, z = x[inside], y[inside], z[inside]
    if len(x) and max(float(np.abs(column).max()) for column in (x, y, z)) > MAX_COORDINATE:
        raise ValueError(f'the cloud has a coordinate beyond {MAX_COORDINATE:g} m in the '
                         f'planning frame')
    return (x, y, z), dropped, outside


def reduce_cloud(points: ArrayLike, resolution: float = DEFAULT_RESOLUTION, *,
                 max_boxes: int = DEFAULT_MAX_BOXES, padding: float = DEFAULT_PADDING,
                 region: tuple[ArrayLike, float] | None = None,
                 previous: ReducedCloud | None = None) -> ReducedCloud:
    """
    Reduce a point cloud to boxes tiling its occupied voxels (see the module docstring).

    :param points: ``(n, 3)`` positions (m) in the planning frame, float32 or float64; NaN or
        infinite rows are dropped.
    :param resolution: the voxel edge ``h`` (m), > 0.
    :param max_boxes: at most this many boxes (>= 8, the octants about the origin): ``h`` is
        doubled until it holds.
    :param padding: how far (m, >= 0) a box reaches beyond its points (within its cells).
    :param region: ``(centre (3,) m, radius m)``: only the points within this ball are kept.
    :param previous: the previous cloud's reduction: returned again (with this cloud's counts)
        when the cells are the same and every point lies in its boxes.
    :return: the cells and boxes; every kept point lies in a box of
        :meth:`ReducedCloud.obstacles` and in a sphere of :meth:`ReducedCloud.spheres`.
    :raises ValueError: for a bad shape, resolution, cap, padding or region, or a finite
        coordinate beyond :data:`MAX_COORDINATE`.
    """
    _check(resolution, max_boxes, padding)
    columns, dropped, outside = _finite(points, region)
    counts = {'kept': len(columns[0]), 'dropped': dropped, 'outside': outside}
    cells, inverse = voxels.unique_cells(*(voxels.cell_index(c, resolution) for c in columns))
    stacked = np.empty((len(columns[0]), 3))
    for axis, column in enumerate(columns):
        stacked[:, axis] = column
    low, high = voxels.group_bounds(inverse, len(cells), stacked, stacked)
    if (previous is not None and previous.source_resolution == resolution
            and previous.max_boxes == max_boxes and previous.padding == padding
            and np.array_equal(previous.source_cells, cells)
            and np.all(low >= previous.box_min[previous.source_box])
            and np.all(high <= previous.box_max[previous.source_box])):
        return dataclasses.replace(previous, **counts)
    source, source_to_cell = cells, np.arange(len(cells))
    edge = float(resolution)
    boxes, bounds, cell_box = voxels.merge_boxes(cells, low, high)
    while len(boxes) > max_boxes:
        # Cells of edge 2h nest those of edge h (floor division rounds towards -inf).
        edge *= 2.0
        cells, parent = voxels.unique_cells(*(cells // 2).T)
        low, high = voxels.group_bounds(parent, len(cells), low, high)
        source_to_cell = parent[source_to_cell]
        boxes, bounds, cell_box = voxels.merge_boxes(cells, low, high)
    box_min = np.maximum(bounds[:, :3] - padding, boxes[:, :3] * edge)
    box_max = np.minimum(bounds[:, 3:] + padding, (boxes[:, 3:] + 1) * edge)
    return ReducedCloud(cells, edge, boxes[:, :3], boxes[:, 3:], box_min, box_max,
                        source_cells=source, source_box=cell_box[source_to_cell],
                        source_resolution=float(resolution), max_boxes=int(max_boxes),
                        padding=float(padding), **counts)
