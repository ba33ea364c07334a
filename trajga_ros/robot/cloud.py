"""
A point cloud reduced to what the clearance can resolve: occupied voxels, merged into boxes.

A depth camera or a lidar gives 10^5 to 10^6 points; the chain's collision check costs one
distance per covering sphere and obstacle, so the planner is handed the cloud's occupied cells
instead, tiled by few boxes. The grid has edge ``h`` (m), is anchored at the planning frame's
origin (cell ``c = floor(p / h)`` per axis) so that a static scene seen by a noisy sensor keeps
the same cells from cloud to cloud. Every point lies in its cell ``[c h, (c + 1) h]``, so the
union of the occupied cells contains the cloud: a path clear of it by ``d`` is clear of the
cloud by at least ``d``; the price is an inflation of at most one cell edge per axis (``h``, 4 cm
at :data:`DEFAULT_RESOLUTION`), the cloud's resolution at that edge. The cells are tiled exactly
by axis-aligned boxes (:func:`merge_cells`: runs along an axis merged along the others), so a dense
wall, floor or table top costs the planner a handful of boxes, not thousands of cells; one
sphere per cell (centre ``(c + 1/2) h``, radius ``h sqrt(3) / 2``) is offered too
(:meth:`ReducedCloud.spheres`). Half sizes and radii grow by :data:`RADIUS_MARGIN` for rounding.

When the boxes are more than ``max_boxes``, the edge is doubled (``h, 2h, 4h, ...``, the coarser
cells nesting the finer ones, still anchored at the origin) until they are few enough: the
planning time stays bounded whatever the sensor sees, at the price of a coarser inflation
(:attr:`ReducedCloud.resolution` says which edge was used). An optional ball ``region`` (e.g.
the arm's reach about its base) drops the points outside it first: no part of the robot can
touch them.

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
from trajga_ros.robot.obstacles import Obstacles

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Default voxel edge h (m): MoveIt's usual octomap resolution is 2.5 cm; at 4 cm an obstacle
#: grows by at most 4 cm per axis, below a Panda's finger width, and a room stays a few thousand
#: cells (a few hundred boxes).
DEFAULT_RESOLUTION = 0.04
#: Default cap on the boxes handed to the planner (the edge is doubled until it holds).
DEFAULT_MAX_BOXES = 128
#: Added to every sphere's radius (m): covers the rounding of ``p / h`` and of the centre for
#: coordinates up to :data:`MAX_COORDINATE` (relative error 1e-16 there: 1e-12 m).
RADIUS_MARGIN = 1e-9
#: Largest coordinate (m) a cloud may hold in the planning frame.
MAX_COORDINATE = 1e4
#: Largest grid (cells) marked in a dense occupancy array; beyond it, cells are sorted.
_DENSE_CELLS = 1 << 22


@dataclass(frozen=True)
class ReducedCloud:
    """
    A reduced cloud: the occupied cells of a grid of edge :attr:`resolution`, merged into boxes.

    :ivar cells: ``(m, 3)`` integer cell indices, sorted lexicographically (the cell of a point
        ``p`` is ``floor(p / resolution)``); two reductions with equal ``cells`` and
        ``resolution`` are the same obstacle.
    :ivar resolution: the edge used (m): the one asked for, or a power-of-two multiple of it.
    :ivar box_lower: ``(b, 3)``, :ivar box_upper: ``(b, 3)`` the first and last cell of each
        box, per axis (:func:`merge_cells`): the boxes tile the cells exactly.
    :ivar source_cells: the cells at :attr:`source_resolution`, the edge asked for (before any
        doubling); :ivar max_boxes: the cap (both for :func:`reduce_cloud`'s ``previous``).
    :ivar kept: points that went into the cells; :ivar dropped: NaN or infinite points;
        :ivar outside: finite points outside the region.
    """

    cells: IntArray
    resolution: float
    box_lower: IntArray
    box_upper: IntArray
    source_cells: IntArray
    source_resolution: float
    max_boxes: int
    kept: int = 0
    dropped: int = 0
    outside: int = 0

    @property
    def count(self) -> int:
        """How many boxes (the obstacles handed to the planner)."""
        return len(self.box_lower)

    @property
    def radius(self) -> float:
        """The radius (m) of a cell's circumscribed sphere (:meth:`spheres`)."""
        return sphere_radius(self.resolution)

    def same_as(self, other: ReducedCloud | None) -> bool:
        """Tell whether ``other`` is the same obstacle (same edge, same cells)."""
        return (other is not None and other.resolution == self.resolution
                and np.array_equal(other.cells, self.cells))

    def obstacles(self) -> Obstacles:
        """
        Return the boxes as :class:`Obstacles` (m), axis-aligned in the planning frame.

        Box ``[lower h, (upper + 1) h]`` per axis, its half sizes grown by
        :data:`RADIUS_MARGIN`: every kept point lies inside one.
        """
        h = self.resolution
        return Obstacles(box_centers=(self.box_lower + self.box_upper + 1) * (h / 2.0),
                         box_half_sizes=(self.box_upper - self.box_lower + 1) * (h / 2.0)
                         + RADIUS_MARGIN,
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


def _cell_index(column: np.ndarray, resolution: float) -> IntArray:
    """``floor(p / h)`` per coordinate, in float64 whatever the column's type."""
    ratio = np.divide(column, resolution, dtype=np.float64)
    return np.floor(ratio, out=ratio).astype(np.int64)


def _unique_cells(cx: IntArray, cy: IntArray, cz: IntArray) -> IntArray:
    """Return the distinct rows of the cell indices ``(cx, cy, cz)``, sorted, shape ``(m, 3)``."""
    if len(cx) == 0:
        return np.zeros((0, 3), dtype=np.int64)
    low = np.array([cx.min(), cy.min(), cz.min()])
    dims = np.array([cx.max(), cy.max(), cz.max()]) - low + 1
    key = ((cx - low[0]) * dims[1] + (cy - low[1])) * dims[2] + (cz - low[2])
    if int(np.prod(dims)) <= _DENSE_CELLS:
        occupied = np.zeros(int(np.prod(dims)), dtype=bool)
        occupied[key] = True
        key = np.flatnonzero(occupied)
    else:
        key = np.unique(key)
    x, rest = np.divmod(key, dims[1] * dims[2])
    y, z = np.divmod(rest, dims[2])
    return np.stack([x + low[0], y + low[1], z + low[2]], axis=1)


def _sort_order(keys: list[IntArray]) -> IntArray:
    """
    Return the order sorting rows by ``keys``, the last key first (as :func:`numpy.lexsort`).

    The keys are packed into one int64 (each offset by its least value) when their spans fit
    in 62 bits, which sorts several times faster; the rows' keys are distinct here.
    """
    lows = [int(key.min()) for key in keys]
    bits = [int(key.max()) - low for key, low in zip(keys, lows)]
    bits = [span.bit_length() for span in bits]
    if sum(bits) > 62:
        return np.lexsort(keys)
    packed = np.zeros(len(keys[0]), dtype=np.int64)
    shift = 0
    for key, low, width in zip(keys, lows, bits):
        packed |= (key - low) << shift
        shift += width
    return np.argsort(packed)


def _merge_along(boxes: IntArray, axis: int) -> IntArray:
    """
    Merge boxes with equal extents on the other axes that touch along ``axis``.

    :param boxes: ``(b, 6)``: each box's first cell (3) then last cell (3), per axis.
    """
    if len(boxes) == 0:
        return boxes
    o1, o2 = (a for a in range(3) if a != axis)
    order = _sort_order([boxes[:, axis], boxes[:, o2 + 3], boxes[:, o2], boxes[:, o1 + 3],
                         boxes[:, o1]])
    boxes = boxes[order]
    head, tail = boxes[1:], boxes[:-1]
    joins = ((head[:, axis] == tail[:, axis + 3] + 1) & (head[:, o1] == tail[:, o1])
             & (head[:, o2] == tail[:, o2]) & (head[:, o1 + 3] == tail[:, o1 + 3])
             & (head[:, o2 + 3] == tail[:, o2 + 3]))
    starts = np.flatnonzero(np.concatenate([[True], ~joins]))
    ends = np.append(starts[1:], len(boxes)) - 1
    merged = boxes[starts]
    merged[:, axis + 3] = boxes[ends, axis + 3]
    return merged


def merge_cells(cells: ArrayLike) -> tuple[IntArray, IntArray]:
    """
    Tile occupied cells with axis-aligned boxes: runs along one axis, merged along the others.

    Greedy, not the fewest boxes, but exact: every cell lies in exactly one box and every
    cell of a box is occupied. Of the six axis orders the one giving the fewest boxes is kept
    (a wall, a floor and a table top seen densely become a few boxes in one order or another).

    :param cells: ``(m, 3)`` distinct integer cell indices.
    :return: ``(lower, upper)``, ``(b, 3)`` each: the first and last cell of each box per axis.
    """
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
    best = np.concatenate([cells, cells], axis=1)
    # The orders share their first merges: 3 + 6 + 6 merges rather than 18.
    for first in range(3):
        once = _merge_along(np.concatenate([cells, cells], axis=1), first)
        for second in (a for a in range(3) if a != first):
            boxes = _merge_along(_merge_along(once, second), 3 - first - second)
            if len(boxes) < len(best):
                best = boxes
    return best[:, :3].copy(), best[:, 3:].copy()


def reduce_cloud(points: ArrayLike, resolution: float = DEFAULT_RESOLUTION, *,
                 max_boxes: int = DEFAULT_MAX_BOXES,
                 region: tuple[ArrayLike, float] | None = None,
                 previous: ReducedCloud | None = None) -> ReducedCloud:
    """
    Reduce a point cloud to its occupied voxels, tiled by boxes (see the module docstring).

    :param points: ``(n, 3)`` positions (m) in the planning frame, float32 or float64; NaN or
        infinite rows are dropped.
    :param resolution: the voxel edge ``h`` (m), > 0.
    :param max_boxes: at most this many boxes (>= 8, the octants about the origin): ``h`` is
        doubled until it holds.
    :param region: ``(centre (3,) m, radius m)``: only the points within this ball are kept.
    :param previous: the previous cloud's reduction: when the new points occupy the same cells
        (at ``resolution``, with the same cap), its cells and boxes are reused rather than
        merged again (a static scene seen at 10 Hz).
    :return: the cells and boxes; every kept point lies in a box of
        :meth:`ReducedCloud.obstacles` and in a sphere of :meth:`ReducedCloud.spheres`.
    :raises ValueError: for a bad shape, resolution, cap or region, or a finite coordinate
        beyond :data:`MAX_COORDINATE`.
    """
    if not (math.isfinite(resolution) and resolution > 0.0):
        raise ValueError(f'the cloud resolution must be a positive number (m), got {resolution}')
    if int(max_boxes) < 8:
        # A cloud about the origin keeps one cell per octant at any edge (cells -1 and 0).
        raise ValueError(f'max_boxes must be at least 8, got {max_boxes}')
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
    cells = _unique_cells(*(_cell_index(column, resolution) for column in (x, y, z)))
    counts = {'kept': len(x), 'dropped': dropped, 'outside': outside}
    if (previous is not None and previous.source_resolution == resolution
            and previous.max_boxes == max_boxes
            and np.array_equal(previous.source_cells, cells)):
        return dataclasses.replace(previous, **counts)
    source = cells
    edge = float(resolution)
    lower, upper = merge_cells(cells)
    while len(lower) > max_boxes:
        # Cells of edge 2h nest those of edge h (floor division rounds towards -inf).
        edge *= 2.0
        cells = _unique_cells(*(cells // 2).T)
        lower, upper = merge_cells(cells)
    return ReducedCloud(cells, edge, lower, upper, source_cells=source,
                        source_resolution=float(resolution), max_boxes=int(max_boxes), **counts)
