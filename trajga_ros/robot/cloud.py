"""
A point cloud reduced to what the clearance can resolve: occupied voxels as covering spheres.

A depth camera or a lidar gives 10^5 to 10^6 points; the chain's collision check costs one
sphere-obstacle distance per covering sphere and obstacle, so the planner is handed the cloud's
occupied cells instead. The grid has edge ``h`` (m), is anchored at the planning frame's origin
(cell ``c = floor(p / h)``, per axis) so that a static scene seen by a noisy sensor keeps the
same cells from cloud to cloud, and each occupied cell becomes the sphere circumscribing it:
centre ``(c + 1/2) h``, radius ``r = h sqrt(3) / 2`` (+ :data:`RADIUS_MARGIN` for rounding).
Every point of a cell lies within ``h sqrt(3) / 2`` of its centre (the half diagonal of the
cube), so the spheres contain every kept point: a path clear of the spheres by ``d`` is clear of
the cloud by at least ``d``; the price is an inflation of at most ``r`` (3.5 cm at the default
``h`` of :data:`DEFAULT_RESOLUTION`), the cloud's own resolution limit at that edge.

When more than ``max_spheres`` cells are occupied, the edge is doubled (``h, 2h, 4h, ...``, the
coarser cells nesting the finer ones, still anchored at the origin) until they are few enough:
the planning time stays bounded whatever the sensor sees, at the price of a coarser inflation
(reported in :attr:`CloudSpheres.resolution`). An optional ball ``region`` (e.g. the arm's reach
about its base) drops the points outside it first: no part of the robot can touch them.

NaN and infinite points are dropped (a depth camera marks pixels without a return that way);
a finite coordinate beyond :data:`MAX_COORDINATE` is refused (it is not a measurement).
Vectorised numpy: a 300,000-point cloud takes about 10 to 20 ms (``benchmarks/cloud.py``).
"""

from __future__ import annotations

from dataclasses import dataclass
import math

import numpy as np
from numpy.typing import ArrayLike, NDArray
from trajga_ros.robot.obstacles import Obstacles

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Default voxel edge h (m): MoveIt's usual octomap resolution is 2.5 cm; 4 cm keeps a room-sized
#: cloud to a few thousand spheres, inflating obstacles by at most h sqrt(3) / 2 = 3.5 cm.
DEFAULT_RESOLUTION = 0.04
#: Default cap on the spheres handed to the planner (the edge is doubled until it holds).
DEFAULT_MAX_SPHERES = 4096
#: Added to every sphere's radius (m): covers the rounding of ``p / h`` and of the centre for
#: coordinates up to :data:`MAX_COORDINATE` (relative error 1e-16 there: 1e-12 m).
RADIUS_MARGIN = 1e-9
#: Largest coordinate (m) a cloud may hold in the planning frame.
MAX_COORDINATE = 1e4
#: Largest grid (cells) marked in a dense occupancy array; beyond it, cells are sorted.
_DENSE_CELLS = 1 << 22


@dataclass(frozen=True)
class CloudSpheres:
    """
    A reduced cloud: one sphere per occupied cell of a grid of edge :attr:`resolution`.

    :ivar cells: ``(m, 3)`` integer cell indices, sorted lexicographically (the cell of a point
        ``p`` is ``floor(p / resolution)``); two reductions with equal ``cells`` and
        ``resolution`` are the same obstacle.
    :ivar resolution: the edge used (m): the one asked for, or a power-of-two multiple of it.
    :ivar radius: every sphere's radius (m), ``resolution * sqrt(3) / 2 + RADIUS_MARGIN``.
    :ivar kept: points that went into the cells; :ivar dropped: NaN or infinite points;
        :ivar outside: finite points outside the region.
    """

    cells: IntArray
    resolution: float
    radius: float
    kept: int = 0
    dropped: int = 0
    outside: int = 0

    @property
    def centers(self) -> FloatArray:
        """The spheres' centres ``(m, 3)`` (m): the cells' centres."""
        return (self.cells + 0.5) * self.resolution

    @property
    def count(self) -> int:
        """How many spheres."""
        return len(self.cells)

    def same_as(self, other: CloudSpheres | None) -> bool:
        """Tell whether ``other`` is the same obstacle (same edge, same cells)."""
        return (other is not None and other.resolution == self.resolution
                and np.array_equal(other.cells, self.cells))

    def obstacles(self) -> Obstacles:
        """Return the spheres as :class:`Obstacles` (no points, boxes or cylinders)."""
        return Obstacles(sphere_centers=self.centers,
                         sphere_radii=np.full(self.count, self.radius))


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


def reduce_cloud(points: ArrayLike, resolution: float = DEFAULT_RESOLUTION, *,
                 max_spheres: int = DEFAULT_MAX_SPHERES,
                 region: tuple[ArrayLike, float] | None = None) -> CloudSpheres:
    """
    Reduce a point cloud to the spheres of its occupied voxels (see the module docstring).

    :param points: ``(n, 3)`` positions (m) in the planning frame, float32 or float64; NaN or
        infinite rows are dropped.
    :param resolution: the voxel edge ``h`` (m), > 0.
    :param max_spheres: at most this many spheres (>= 8, the octants about the origin): ``h``
        is doubled until it holds.
    :param region: ``(centre (3,) m, radius m)``: only the points within this ball are kept.
    :return: the spheres; every kept point lies within :attr:`CloudSpheres.radius` of the
        centre of its cell.
    :raises ValueError: for a bad shape, resolution, cap or region, or a finite coordinate
        beyond :data:`MAX_COORDINATE`.
    """
    if not (math.isfinite(resolution) and resolution > 0.0):
        raise ValueError(f'the cloud resolution must be a positive number (m), got {resolution}')
    if int(max_spheres) < 8:
        # A cloud about the origin keeps one cell per octant at any edge (cells -1 and 0).
        raise ValueError(f'max_spheres must be at least 8, got {max_spheres}')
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
    edge = float(resolution)
    while len(cells) > max_spheres:
        # Cells of edge 2h nest those of edge h (floor division rounds towards -inf).
        edge *= 2.0
        cells = _unique_cells(*(cells // 2).T)
    return CloudSpheres(cells, edge, sphere_radius(edge), kept=len(x), dropped=dropped,
                        outside=outside)
