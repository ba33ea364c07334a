"""
Which triangles a ball holds, and the greedy set cover over those sets, for the covering fit.

A ball ``(c, r)`` holds a triangle when its three vertices lie within ``r`` of ``c`` (a ball is
convex, so it then holds the whole triangle). The sets are compressed rows (``indptr``,
triangle indices, each one's need: the radius the centre needs for it, m). The compiled twins
are in :mod:`trajga_ros.fast.chain_mesh`; the numpy functions here are their oracle and the
fallback without numba.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]


def _compiled() -> bool:
    from trajga_ros import fast
    return fast.available()


def held_sets(centres: FloatArray, radii: FloatArray, vertices: FloatArray,
              faces: IntArray) -> tuple[IntArray, IntArray, FloatArray]:
    """
    Triangles (rows of ``faces`` into ``vertices``, m) each ball holds, compressed by ball.

    :return: ``indptr`` ``(p + 1,)``, triangle indices (ascending within a row in the
        reference; in the compiled twin, by their first vertex's x), needs (m).
    """
    centres = np.ascontiguousarray(centres, dtype=float).reshape(-1, 3)
    radii = np.ascontiguousarray(radii, dtype=float).reshape(-1)
    faces = np.ascontiguousarray(faces, dtype=np.int64).reshape(-1, 3)
    if not _compiled():
        return held_sets_reference(centres, radii, vertices, faces)
    from trajga_ros.fast import chain_mesh
    # the slices are read along the widest axis, which is made x
    axis = int(np.argmax(np.ptp(vertices, axis=0))) if len(vertices) else 0
    swap = [axis] + [i for i in range(3) if i != axis]
    vertices = np.ascontiguousarray(vertices[:, swap], dtype=float)
    centres = np.ascontiguousarray(centres[:, swap])
    keys = vertices[faces[:, 0], 0] if len(faces) else np.zeros(0)
    order = np.argsort(keys, kind='stable').astype(np.int64)
    return chain_mesh.held_sets(centres, radii, vertices, faces, order,
                                np.ascontiguousarray(keys[order]))


def held_sets_reference(centres: FloatArray, radii: FloatArray, vertices: FloatArray,
                        faces: IntArray) -> tuple[IntArray, IntArray, FloatArray]:
    """:func:`held_sets` in numpy (dense, in chunks of balls)."""
    indptr, index, need = [0], [], []
    step = max(1, 2_000_000 // max(len(faces), 1))
    for start in range(0, len(centres), step):
        chunk = centres[start:start + step]
        distance = np.linalg.norm(chunk[:, None, :] - vertices[None, :, :], axis=-1)
        needs = distance[:, faces].max(axis=-1)  # (p, t)
        for row, r in zip(needs, radii[start:start + step]):
            mine = np.flatnonzero(row <= r)
            index.append(mine)
            need.append(row[mine])
            indptr.append(indptr[-1] + len(mine))
    return (np.array(indptr, dtype=np.int64),
            np.concatenate(index).astype(np.int64) if index else np.zeros(0, np.int64),
            np.concatenate(need) if need else np.zeros(0))


def greedy(indptr: IntArray, index: IntArray, columns: int, budget: int) -> list[int] | None:
    """
    Greedy set cover (Chvatal 1979) of the columns some row covers; ties to the lowest row.

    :return: the chosen rows in order, or None when more than ``budget`` are needed.
    """
    if _compiled():
        from trajga_ros.fast import chain_mesh
        rows = chain_mesh.greedy_cover(np.ascontiguousarray(indptr, dtype=np.int64),
                                       np.ascontiguousarray(index, dtype=np.int64),
                                       int(columns), int(budget))
        return None if len(rows) == 1 and rows[0] < 0 else rows.tolist()
    return greedy_reference(indptr, index, columns, budget)


def greedy_reference(indptr: IntArray, index: IntArray, columns: int,
                     budget: int) -> list[int] | None:
    """:func:`greedy` in numpy (a dense row-by-column matrix)."""
    rows = len(indptr) - 1
    covers = np.zeros((rows, columns), dtype=bool)
    covers[np.repeat(np.arange(rows), np.diff(indptr)), index] = True
    uncovered = covers.any(axis=0)
    counts = covers.sum(axis=1).astype(np.int64)
    chosen: list[int] = []
    while uncovered.any():
        if len(chosen) == budget:
            return None
        best = int(np.argmax(counts))
        chosen.append(best)
        newly = covers[best] & uncovered
        uncovered &= ~newly
        counts -= covers[:, newly].sum(axis=1)
    return chosen
