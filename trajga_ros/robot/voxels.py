"""
Voxel grid arithmetic for point clouds: cells, points per cell, and boxes tiling the cells.

The helpers of :mod:`trajga_ros.robot.cloud`, vectorised numpy over integer cell indices
(``c = floor(p / h)`` per axis). :func:`merge_boxes` tiles a set of cells exactly by
axis-aligned boxes (greedy: runs along one axis, merged along the second, then the third; of
the six axis orders the fewest boxes are kept) and carries with each box the bounding box of
the points in its cells.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: Largest grid (cells) marked in a dense occupancy array; beyond it, cells are sorted.
DENSE_CELLS = 1 << 22


def cell_index(column: np.ndarray, resolution: float) -> IntArray:
    """Return ``floor(p / h)`` of every coordinate (``h = resolution``, m), in float64."""
    ratio = np.divide(column, resolution, dtype=np.float64)
    return np.floor(ratio, out=ratio).astype(np.int64)


def unique_cells(cx: IntArray, cy: IntArray, cz: IntArray) -> tuple[IntArray, IntArray]:
    """
    Return the distinct cells ``(m, 3)``, sorted lexicographically, and each input's row.

    :return: ``(cells, inverse)``: ``cells[inverse[i]] == (cx[i], cy[i], cz[i])``.
    """
    if len(cx) == 0:
        return np.zeros((0, 3), dtype=np.int64), np.zeros(0, dtype=np.int64)
    low = np.array([cx.min(), cy.min(), cz.min()])
    dims = np.array([cx.max(), cy.max(), cz.max()]) - low + 1
    key = ((cx - low[0]) * dims[1] + (cy - low[1])) * dims[2] + (cz - low[2])
    if int(np.prod(dims)) <= DENSE_CELLS:
        occupied = np.zeros(int(np.prod(dims)), dtype=bool)
        occupied[key] = True
        rank = np.cumsum(occupied) - 1
        inverse = rank[key]
        key = np.flatnonzero(occupied)
    else:
        key, inverse = np.unique(key, return_inverse=True)
    x, rest = np.divmod(key, dims[1] * dims[2])
    y, z = np.divmod(rest, dims[2])
    return np.stack([x + low[0], y + low[1], z + low[2]], axis=1), inverse.reshape(-1)


def group_bounds(inverse: IntArray, count: int, lows: FloatArray,
                 highs: FloatArray) -> tuple[FloatArray, FloatArray]:
    """
    Bound rows by group: the least ``lows`` and the largest ``highs`` of each group.

    :param inverse: ``(n,)`` each row's group in ``0 .. count - 1`` (every group non-empty).
    :param lows: ``(n, 3)``; :param highs: ``(n, 3)`` (the same array for points).
    :return: ``(count, 3)`` each.
    """
    low, high = np.full((count, 3), np.inf), np.full((count, 3), -np.inf)
    for axis in range(3):
        np.minimum.at(low[:, axis], inverse, lows[:, axis])
        np.maximum.at(high[:, axis], inverse, highs[:, axis])
    return low, high


def _sort_order(keys: list[IntArray]) -> IntArray:
    """
    Return the order sorting rows by ``keys``, the last key first (as :func:`numpy.lexsort`).

    The keys are packed into one int64 (each offset by its least value) when their spans fit
    in 62 bits, which sorts several times faster; the rows' keys are distinct here.
    """
    lows = [int(key.min()) for key in keys]
    bits = [(int(key.max()) - low).bit_length() for key, low in zip(keys, lows)]
    if sum(bits) > 62:
        return np.lexsort(keys)
    packed = np.zeros(len(keys[0]), dtype=np.int64)
    shift = 0
    for key, low, width in zip(keys, lows, bits):
        packed |= (key - low) << shift
        shift += width
    return np.argsort(packed)


def _merge_along(boxes: IntArray, bounds: FloatArray,
                 axis: int) -> tuple[IntArray, FloatArray, IntArray]:
    """
    Merge boxes with equal extents on the other axes that touch along ``axis``.

    :param boxes: ``(b, 6)`` each box's first cell (3) then last cell (3).
    :param bounds: ``(b, 6)`` the least (3) and largest (3) coordinates of its points (m).
    :return: the merged boxes and bounds, and each input box's merged box ``(b,)``.
    """
    o1, o2 = (a for a in range(3) if a != axis)
    order = _sort_order([boxes[:, axis], boxes[:, o2 + 3], boxes[:, o2], boxes[:, o1 + 3],
                         boxes[:, o1]])
    boxes, bounds = boxes[order], bounds[order]
    head, tail = boxes[1:], boxes[:-1]
    joins = ((head[:, axis] == tail[:, axis + 3] + 1) & (head[:, o1] == tail[:, o1])
             & (head[:, o2] == tail[:, o2]) & (head[:, o1 + 3] == tail[:, o1 + 3])
             & (head[:, o2 + 3] == tail[:, o2 + 3]))
    starting = np.concatenate([[True], ~joins])
    starts = np.flatnonzero(starting)
    ends = np.append(starts[1:], len(boxes)) - 1
    merged = boxes[starts]
    merged[:, axis + 3] = boxes[ends, axis + 3]
    merged_bounds = np.concatenate([np.minimum.reduceat(bounds[:, :3], starts, axis=0),
                                    np.maximum.reduceat(bounds[:, 3:], starts, axis=0)], axis=1)
    target = np.empty(len(boxes), dtype=np.int64)
    target[order] = np.cumsum(starting) - 1
    return merged, merged_bounds, target


def merge_boxes(cells: IntArray, low: FloatArray,
                high: FloatArray) -> tuple[IntArray, FloatArray, IntArray]:
    """
    Tile occupied cells exactly with axis-aligned boxes (see the module docstring).

    Every cell lies in exactly one box and every cell of a box is occupied.

    :param cells: ``(m, 3)`` distinct cells; :param low: ``(m, 3)``, :param high: ``(m, 3)``
        the bounds (m) of the points in each cell.
    :return: ``(boxes (b, 6), bounds (b, 6), cell_box (m,))``: each box's first and last cell,
        the bounds of its points (least, then largest), and each cell's box.
    """
    cells = np.asarray(cells, dtype=np.int64).reshape(-1, 3)
    start = (np.concatenate([cells, cells], axis=1), np.concatenate([low, high], axis=1))
    best = (*start, np.arange(len(cells)))
    if len(cells) == 0:
        return best
    # The orders share their first merges: 3 + 6 + 6 merges rather than 18.
    for first in range(3):
        once = _merge_along(*start, first)
        for second in (a for a in range(3) if a != first):
            twice = _merge_along(*once[:2], second)
            boxes, bounds, third = _merge_along(*twice[:2], 3 - first - second)
            if len(boxes) < len(best[0]):
                best = (boxes, bounds, third[twice[2][once[2]]])
    return best
