"""
Compiled mesh queries for fitting chain coverings: signed depth of points in a triangle soup.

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


def warm_up() -> None:
    """Compile (or load) the kernel with the argument types the covering passes."""
    triangle = np.array([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]])
    signed_depth(np.zeros((1, 3)), triangle)
