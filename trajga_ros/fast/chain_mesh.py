"""
Compiled mesh queries for fitting chain coverings: signed depth, held triangles, set cover.

The same arithmetic as :func:`trajga_ros.robot.chain.meshes.signed_depth` (the reference):
the exact point-triangle distance by Voronoi regions (Ericson, "Real-Time Collision
Detection", 5.1.5) and the generalised winding number (Van Oosterom and Strackee's solid
angle), inside when above 1/2. Lengths in metres.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def _closest_distance2(px: float, py: float, pz: float, t: np.ndarray) -> float:
    """Squared distance from a point to one triangle ``t`` (3, 3)."""
    ax, ay, az = t[0, 0], t[0, 1], t[0, 2]
    abx, aby, abz = t[1, 0] - ax, t[1, 1] - ay, t[1, 2] - az
    acx, acy, acz = t[2, 0] - ax, t[2, 1] - ay, t[2, 2] - az
    apx, apy, apz = px - ax, py - ay, pz - az
    d1 = abx * apx + aby * apy + abz * apz
    d2 = acx * apx + acy * apy + acz * apz
    if d1 <= 0.0 and d2 <= 0.0:
        qx, qy, qz = ax, ay, az
    else:
        bpx, bpy, bpz = px - t[1, 0], py - t[1, 1], pz - t[1, 2]
        d3 = abx * bpx + aby * bpy + abz * bpz
        d4 = acx * bpx + acy * bpy + acz * bpz
        cpx, cpy, cpz = px - t[2, 0], py - t[2, 1], pz - t[2, 2]
        d5 = abx * cpx + aby * cpy + abz * cpz
        d6 = acx * cpx + acy * cpy + acz * cpz
        vc = d1 * d4 - d3 * d2
        vb = d5 * d2 - d1 * d6
        va = d3 * d6 - d5 * d4
        if d3 >= 0.0 and d4 <= d3:
            qx, qy, qz = t[1, 0], t[1, 1], t[1, 2]
        elif d6 >= 0.0 and d5 <= d6:
            qx, qy, qz = t[2, 0], t[2, 1], t[2, 2]
        elif vc <= 0.0 and d1 >= 0.0 and d3 <= 0.0:
            s = d1 / (d1 - d3) if d1 != d3 else 0.0
            qx, qy, qz = ax + s * abx, ay + s * aby, az + s * abz
        elif vb <= 0.0 and d2 >= 0.0 and d6 <= 0.0:
            s = d2 / (d2 - d6) if d2 != d6 else 0.0
            qx, qy, qz = ax + s * acx, ay + s * acy, az + s * acz
        elif va <= 0.0 and d4 - d3 >= 0.0 and d5 - d6 >= 0.0:
            den = (d4 - d3) + (d5 - d6)
            s = (d4 - d3) / den if den != 0.0 else 0.0
            qx = t[1, 0] + s * (t[2, 0] - t[1, 0])
            qy = t[1, 1] + s * (t[2, 1] - t[1, 1])
            qz = t[1, 2] + s * (t[2, 2] - t[1, 2])
        else:
            den = va + vb + vc
            if den == 0.0:
                den = 1e-300
            v, w = vb / den, vc / den
            qx, qy, qz = ax + abx * v + acx * w, ay + aby * v + acy * w, az + abz * v + acz * w
    return (px - qx) ** 2 + (py - qy) ** 2 + (pz - qz) ** 2


@numba.njit(cache=True)
def _solid_angle(px: float, py: float, pz: float, t: np.ndarray) -> float:
    """Signed solid angle (sr) of triangle ``t`` seen from the point."""
    ax, ay, az = t[0, 0] - px, t[0, 1] - py, t[0, 2] - pz
    bx, by, bz = t[1, 0] - px, t[1, 1] - py, t[1, 2] - pz
    cx, cy, cz = t[2, 0] - px, t[2, 1] - py, t[2, 2] - pz
    la = math.sqrt(ax * ax + ay * ay + az * az)
    lb = math.sqrt(bx * bx + by * by + bz * bz)
    lc = math.sqrt(cx * cx + cy * cy + cz * cz)
    num = ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    den = (la * lb * lc + (ax * bx + ay * by + az * bz) * lc + (bx * cx + by * cy + bz * cz) * la
           + (cx * ax + cy * ay + cz * az) * lb)
    return 2.0 * math.atan2(num, den)


@numba.njit(cache=True)
def signed_depth(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """Signed distance (m) of points ``(p, 3)`` to the solid of triangles ``(t, 3, 3)``: > 0 in."""
    out = np.empty(points.shape[0])
    for i in range(points.shape[0]):
        px, py, pz = points[i, 0], points[i, 1], points[i, 2]
        best = np.inf
        winding = 0.0
        for k in range(triangles.shape[0]):
            d2 = _closest_distance2(px, py, pz, triangles[k])
            if d2 < best:
                best = d2
            winding += _solid_angle(px, py, pz, triangles[k])
        distance = math.sqrt(best)
        out[i] = distance if winding / (4.0 * math.pi) > 0.5 else -distance
    return out


@numba.njit(cache=True)
def _need(px: float, py: float, pz: float, vertices: np.ndarray, face: np.ndarray) -> float:
    """Radius (m) a ball at the point needs to hold the triangle's three vertices."""
    best = 0.0
    for j in range(3):
        v = face[j]
        d = ((px - vertices[v, 0]) ** 2 + (py - vertices[v, 1]) ** 2
             + (pz - vertices[v, 2]) ** 2)
        if d > best:
            best = d
    return math.sqrt(best)


@numba.njit(cache=True)
def _held_row(p: int, centres: np.ndarray, radii: np.ndarray, vertices: np.ndarray,
              faces: np.ndarray, order: np.ndarray, keys: np.ndarray, index: np.ndarray,
              need: np.ndarray, start: int, write: bool) -> int:
    """Count (and with ``write`` store from ``start``) the triangles ball ``p`` holds."""
    px, py, pz, r = centres[p, 0], centres[p, 1], centres[p, 2], radii[p]
    low = np.searchsorted(keys, px - r)
    high = np.searchsorted(keys, px + r, side='right')
    found = 0
    for k in range(low, high):
        t = order[k]
        n = _need(px, py, pz, vertices, faces[t])
        if n <= r:
            if write:
                index[start + found] = t
                need[start + found] = n
            found += 1
    return found


@numba.njit(cache=True)
def held_sets(centres: np.ndarray, radii: np.ndarray, vertices: np.ndarray, faces: np.ndarray,
              order: np.ndarray, keys: np.ndarray) -> tuple:
    """
    Triangles each ball holds (all three vertices within its radius), as compressed rows.

    :param order: the triangles sorted by their first vertex's x (m); :param keys: those x.
        A triangle held by a ball has that vertex within ``[x - r, x + r]``: only that slice
        of ``order`` is read.
    :return: ``indptr`` ``(p + 1,)``, triangle indices, and each one's need (m): the
        radius the ball at that centre needs for that triangle.
    """
    count = centres.shape[0]
    indptr = np.zeros(count + 1, dtype=np.int64)
    index = np.empty(0, dtype=np.int64)
    need = np.empty(0)
    for p in range(count):
        indptr[p + 1] = indptr[p] + _held_row(p, centres, radii, vertices, faces, order, keys,
                                              index, need, 0, False)
    index = np.empty(indptr[count], dtype=np.int64)
    need = np.empty(indptr[count])
    for p in range(count):
        _held_row(p, centres, radii, vertices, faces, order, keys, index, need, indptr[p], True)
    return indptr, index, need


@numba.njit(cache=True)
def greedy_cover(indptr: np.ndarray, index: np.ndarray, columns: int, budget: int) -> np.ndarray:
    """
    Greedy set cover (Chvatal 1979): the row covering most uncovered columns, each time.

    Rows are compressed (``indptr``, ``index``); ties go to the lowest row. Columns no row
    covers are left. :return: the chosen rows, or ``[-1]`` when more than ``budget`` are
    needed.
    """
    rows = indptr.shape[0] - 1
    counts = np.empty(rows, dtype=np.int64)
    for p in range(rows):
        counts[p] = indptr[p + 1] - indptr[p]
    # the rows of each column (the transpose), to update the counts
    col_count = np.zeros(columns + 1, dtype=np.int64)
    for e in range(index.shape[0]):
        col_count[index[e] + 1] += 1
    for c in range(columns):
        col_count[c + 1] += col_count[c]
    col_rows = np.empty(index.shape[0], dtype=np.int64)
    fill = col_count[:-1].copy()
    for p in range(rows):
        for e in range(indptr[p], indptr[p + 1]):
            col_rows[fill[index[e]]] = p
            fill[index[e]] += 1
    covered = np.zeros(columns, dtype=np.bool_)
    chosen = np.empty(max(budget, 0) + 1, dtype=np.int64)
    picked = 0
    while True:
        best, most = -1, 0
        for p in range(rows):
            if counts[p] > most:
                best, most = p, counts[p]
        if best < 0:
            break
        if picked == budget:
            return np.full(1, -1, dtype=np.int64)
        chosen[picked] = best
        picked += 1
        for e in range(indptr[best], indptr[best + 1]):
            c = index[e]
            if not covered[c]:
                covered[c] = True
                for f in range(col_count[c], col_count[c + 1]):
                    counts[col_rows[f]] -= 1
    return chosen[:picked].copy()


def warm_up() -> None:
    """Compile (or load) the kernels with the argument types the covering passes."""
    triangle = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])
    signed_depth(np.zeros((1, 3)), triangle)
    faces = np.array([[0, 1, 2]], dtype=np.int64)
    sets = held_sets(np.zeros((1, 3)), np.ones(1), triangle[0], faces,
                     np.zeros(1, dtype=np.int64), np.zeros(1))
    greedy_cover(sets[0], sets[1], 1, 4)
