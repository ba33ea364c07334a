"""
Spheres that provably cover a link's collision geometry, fitted tightly, with a stated bound.

**Cover.** Every triangle of an element (after midpoint subdivision, which leaves the surface as
it is) is assigned to one sphere that holds its three vertices; a ball is convex, so it holds
the whole triangle, and the union of the spheres holds the element's surface. (The solid inside
is held too against any obstacle that reaches it from outside: a connected obstacle that meets
the solid but no sphere would have to lie wholly inside the link.) A URDF ``<sphere>`` is its own
covering, exactly.

**Bound.** For a sphere of centre ``c`` and radius ``r`` whose centre lies at depth ``d`` inside
the element's solid (:func:`~trajga_ros.robot.chain.meshes.signed_depth`, ``d < 0`` outside),
every point ``x`` of the ball outside the solid is within ``r - d`` of the solid: the segment
from ``c`` to ``x`` leaves the solid at a point ``y`` with ``|y - c| >= d``, and
``|x - y| = |x - c| - |y - c| <= r - d`` (for ``d < 0``, ``|x - c| + |d|``). The covering's bound
is the largest ``r - d`` over its spheres: how far (m) the union may reach beyond the geometry,
an upper bound, not an estimate.

**Fit.** The element's triangles are bisected (:func:`pieces`) to edges of a few millimetres.
Candidate centres lie inside the solid: a grid over the element's box and points stepped inward
from the surface along the normals, kept where nearly medial (depth at least 0.7 of the step).
At a target excess ``eps`` a candidate of depth ``d`` may take every triangle whose three
vertices lie within ``d + eps`` (its excess ``max_v |p - v| - d`` is then at most ``eps``); a
greedy set cover (Chvatal 1979, :mod:`.cover_sets`) picks centres until every triangle is
taken, then the triangles left get their own candidates (stepped inward from their centroids),
and any still left a sphere at the centroid. The smallest ``eps`` of :data:`EXCESS_LADDER`
that needs at most ``max_spheres`` spheres wins (bisection); each triangle then goes to the
chosen sphere of least excess and each radius shrinks to hold exactly its triangles. The bound
is computed afresh from the final spheres, never assumed from ``eps``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from trajga_ros.robot.chain import cover_sets, meshes
from trajga_ros.robot.chain.urdf import Geometry

FloatArray = NDArray[np.float64]

#: Target excesses (m) tried in turn, smallest first.
EXCESS_LADDER = (0.0005, 0.00075, 0.001, 0.00125, 0.0015, 0.00175, 0.002, 0.0025, 0.003,
                 0.0035, 0.004, 0.005, 0.006, 0.008, 0.01, 0.015, 0.02, 0.03, 0.05)
#: Surface triangles whose inward normals carry candidate centres, and steps along each.
CANDIDATE_TRIANGLES, CANDIDATE_STEPS = 2000, 16
#: Most triangles an element is cut into for the fit.
MAX_PIECES = 20000
#: Radius added to every sphere (m): rounding of the vertex distances.
ROUNDING = 1e-9


@dataclass(frozen=True)
class Covering:
    """
    Spheres covering geometry, in one frame (m).

    :param centers: ``(s, 3)``; :param radii: ``(s,)``.
    :param bound: how far the union may reach beyond the geometry (m); see the module docstring.
    """

    centers: FloatArray
    radii: FloatArray
    bound: float

    def moved(self, pose: FloatArray) -> Covering:
        """Return the same covering in another frame (``pose`` maps this frame to that one)."""
        return Covering(self.centers @ pose[:3, :3].T + pose[:3, 3], self.radii, self.bound)


def pieces(triangles: FloatArray, edge: float) -> FloatArray:
    """
    Cut an element's triangles into the pieces the fit assigns to spheres.

    ``triangles`` are bisected to edges of at most ``edge`` (m), the edge raised by a quarter
    at a time while that makes more than :data:`MAX_PIECES` (or 1.5 times the element's own
    count, when larger: a fine mesh's long slivers are still cut); the pieces tile the
    element's surface exactly (:func:`~trajga_ros.robot.chain.meshes.subdivide`).
    """
    limit = max(MAX_PIECES, int(1.5 * len(triangles)))
    edge = max(edge, float(np.sqrt(_area(triangles) / limit)))
    while True:
        split = meshes.subdivide(triangles, edge)
        if len(split) <= limit:
            return split
        edge *= 1.25


def cover_element(geometry: Geometry, max_spheres: int = 512, edge: float = 0.003,
                  target: float = 0.0, seed: int = 0) -> Covering:
    """
    Cover one collision element in its link's frame (module docstring).

    :param max_spheres: spheres allowed for the element.
    :param target: excess (m) good enough: no smaller one of the ladder is tried.
    :param edge: longest triangle edge (m) after subdivision (:func:`pieces`).
    :param seed: of the subsample of candidate centres.
    """
    if geometry.kind == 'sphere':
        return Covering(geometry.origin[None, :3, 3].copy(), np.array([geometry.size[0]]), 0.0)
    if geometry.kind == 'cylinder' and geometry.size[1] >= 2.0 * geometry.size[0]:
        return cover_rod(geometry, max_spheres, target)
    original = meshes.element_triangles(geometry)
    oriented = geometry.kind != 'mesh' or meshes.consistent(original)
    triangles = pieces(original, edge)
    fit = _Fit(original, triangles, oriented, np.random.default_rng(seed))
    best = None
    low = int(np.searchsorted(EXCESS_LADDER, target - 1e-12))
    high = len(EXCESS_LADDER) - 1
    while low <= high:  # the smallest excess of the ladder within the budget (bisection)
        middle = (low + high) // 2
        picked = fit.cover(EXCESS_LADDER[middle], max_spheres)
        if picked is not None:
            best, high = picked, middle - 1
        else:
            low = middle + 1
    if best is None:
        best = fit.cover(EXCESS_LADDER[-1], None)
    centers, reach = best
    owner = fit.assign(centers, reach)
    mine = [np.flatnonzero(owner == k) for k in range(len(centers))]
    keep = [k for k in range(len(centers)) if len(mine[k])]
    centers = centers[keep]
    radii = np.array([_exact_need(centers[j], triangles[mine[k]])
                      for j, k in enumerate(keep)]) + ROUNDING
    bounds = radii - meshes.signed_depth(centers, original, oriented)
    return Covering(centers, radii, float(np.max(bounds)))


class _Fit:
    """
    One element's fit: candidate centres with their depths, and covers at a target excess.

    A candidate of depth ``d`` may take, at excess ``eps``, every triangle within ``d + eps``.
    """

    def __init__(self, original: FloatArray, triangles: FloatArray, oriented: bool,
                 rng: np.random.Generator) -> None:
        self.original, self.triangles, self.oriented = original, triangles, oriented
        vertices, faces = np.unique(triangles.reshape(-1, 3), axis=0, return_inverse=True)
        self.vertices, self.faces = vertices, faces.reshape(-1, 3).astype(np.int64)
        points, depth = _candidates(original, triangles,
                                    np.ptp(original.reshape(-1, 3), axis=0), rng, oriented)
        self.points, self.depth = points[depth > 0], depth[depth > 0]
        self.own = _own_candidates(triangles, oriented)  # (t, k, 3)
        self.own_depth = np.full(self.own.shape[:2], np.nan)

    def _own_depth(self, rows: NDArray[np.int64]) -> FloatArray:
        todo = rows[np.isnan(self.own_depth[rows, 0])]
        if len(todo):
            flat = self.own[todo].reshape(-1, 3)
            self.own_depth[todo] = meshes.signed_depth(flat, self.original, self.oriented) \
                .reshape(len(todo), -1)
        return self.own_depth[rows]

    def cover(self, eps: float, budget: int | None) -> tuple[FloatArray, FloatArray] | None:
        """
        Centres and their reaches (m) taking every triangle within excess ``eps``, or None.

        First the shared candidates (greedy), then the triangles left to their own candidates
        (greedy among those), then a sphere at a left triangle's centroid (whose excess is its
        circumradius less the centroid's depth, possibly above ``eps``). None when more than
        ``budget`` spheres are needed.
        """
        count = len(self.faces)
        limit = count if budget is None else budget
        sets = cover_sets.held_sets(self.points, self.depth + eps, self.vertices, self.faces)
        rows = cover_sets.greedy(sets[0], sets[1], count, limit)
        if rows is None:
            return None
        left = np.ones(count, dtype=bool)
        for row in rows:
            left[sets[1][sets[0][row]:sets[0][row + 1]]] = False
        centres, reach = [self.points[rows]], [self.depth[rows] + eps]
        rest = np.flatnonzero(left)
        if len(rest) > 8 * (limit - len(rows)):
            return None  # the shared candidates leave too much for the budget
        if len(rest):
            own = self.own[rest].reshape(-1, 3)
            depth = self._own_depth(rest).reshape(-1)
            inside = depth > 0
            own, depth = own[inside], depth[inside]
            sets = cover_sets.held_sets(own, depth + eps, self.vertices, self.faces[rest])
            extra = cover_sets.greedy(sets[0], sets[1], len(rest), limit - len(rows))
            if extra is None:
                return None
            for row in extra:
                left[rest[sets[1][sets[0][row]:sets[0][row + 1]]]] = False
            centres.append(own[extra])
            reach.append(depth[extra] + eps)
        rest = np.flatnonzero(left)
        if sum(len(r) for r in reach) + len(rest) > limit:
            return None
        if len(rest):  # a sphere at the centroid holding the triangle exactly
            middle = self.triangles[rest].mean(axis=1)
            centres.append(middle)
            reach.append(np.max(np.linalg.norm(self.triangles[rest] - middle[:, None], axis=2),
                                axis=1) * (1.0 + 1e-9) + 1e-12)
        return np.concatenate(centres), np.concatenate(reach)

    def assign(self, centres: FloatArray, reach: FloatArray) -> NDArray[np.int64]:
        """Give each triangle to the sphere holding it at the least excess (need - depth)."""
        indptr, index, need = cover_sets.held_sets(centres, reach, self.vertices, self.faces)
        depth = meshes.signed_depth(centres, self.original, self.oriented)
        row = np.repeat(np.arange(len(centres)), np.diff(indptr))
        excess = need - depth[row]
        best = np.full(len(self.faces), np.inf)
        owner = np.full(len(self.faces), -1, dtype=np.int64)
        order = np.argsort(excess, kind='stable')[::-1]  # the least excess written last
        best[index[order]] = excess[order]
        owner[index[order]] = row[order]
        if np.any(owner < 0):
            raise AssertionError('a triangle left without a sphere')  # never: each was taken
        return owner


def cover_rod(geometry: Geometry, max_spheres: int, target: float = 0.0) -> Covering:
    """
    Cover a cylinder (radius ``a``, length ``L >= 2 a``) with spheres on its axis.

    ``m`` equal slabs of thickness ``s = L / m`` (``s <= 2 a``); each slab is held by the ball
    at its centre of radius ``sqrt(a^2 + s^2 / 4)``. A centre lies at depth ``min(a, z)`` (``z``
    its distance to the nearer end face), so the bound is the largest
    ``sqrt(a^2 + s^2 / 4) - min(a, z)``; ``m`` the fewest for which the middle spheres'
    ``sqrt(a^2 + s^2 / 4) - a`` is within ``target`` (at most ``max_spheres``, unless the
    slabs would be thicker than ``2 a``).
    """
    radius, length = geometry.size
    slab = 2.0 * np.sqrt(max((radius + target) ** 2 - radius ** 2, 1e-18))
    count = max(int(np.ceil(length / (2.0 * radius))),
                min(max_spheres, int(np.ceil(length / slab))))
    slab = length / count
    z = -length / 2.0 + slab * (np.arange(count) + 0.5)
    local = np.stack([np.zeros(count), np.zeros(count), z], axis=1)
    radii = np.full(count, np.hypot(radius, slab / 2.0)) + ROUNDING
    depth = np.minimum(radius, length / 2.0 - np.abs(z))
    centers = local @ geometry.origin[:3, :3].T + geometry.origin[:3, 3]
    return Covering(centers, radii, float(np.max(radii - depth)))


def _area(triangles: FloatArray) -> float:
    cross = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    return float(np.sum(np.linalg.norm(cross, axis=1)) / 2.0)


def _candidates(original: FloatArray, triangles: FloatArray, extent: FloatArray,
                rng: np.random.Generator, oriented: bool) -> tuple[FloatArray, FloatArray]:
    """
    Place candidate centres, with their depths (m): a grid over the box, near-medial points.

    A near-medial point is ``s - t n`` (``s`` on the surface, ``n`` its outward normal) whose
    depth is at least ``0.7 t``: nearly the largest ball inside touching the surface at ``s``.
    """
    low = original.reshape(-1, 3).min(axis=0)
    step = max(float(extent.max()) / 12.0, 1e-6)
    counts = [max(1, int(np.ceil(extent[i] / step))) for i in range(3)]
    axes = [low[i] + (np.arange(counts[i]) + 0.5) * (extent[i] / counts[i]) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing='ij'), axis=-1).reshape(-1, 3)
    picked = triangles[rng.choice(len(triangles), min(CANDIDATE_TRIANGLES, len(triangles)),
                                  replace=False)]
    normal = np.cross(picked[:, 1] - picked[:, 0], picked[:, 2] - picked[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    if not oriented:  # normals of either sign
        normal = np.concatenate([normal, -normal])
        picked = np.concatenate([picked, picked])
    steps = np.geomspace(0.0002, max(float(extent.max()) / 2.0, 0.001), CANDIDATE_STEPS)
    inward = picked.mean(axis=1)[:, None, :] - steps[None, :, None] * normal[:, None, :]
    inward = inward.reshape(-1, 3)
    depth = meshes.signed_depth(inward, original, oriented)
    medial = depth >= 0.7 * np.tile(steps, len(picked))
    return (np.concatenate([grid, inward[medial]]),
            np.concatenate([meshes.signed_depth(grid, original, oriented), depth[medial]]))


def _exact_need(center: FloatArray, triangles: FloatArray) -> float:
    """Radius (m, float64) that holds every vertex of ``triangles`` around ``center``."""
    return float(np.max(np.linalg.norm(triangles.reshape(-1, 3) - center, axis=1)))


def _own_candidates(triangles: FloatArray, oriented: bool) -> FloatArray:
    """
    Centres of each triangle's own, ``(t, 4, 3)``: stepped inward from its centroid.

    Steps of 0.5, 1, 2 and 4 times its circumradius along the inward normal (outward normals
    assumed); for a soup of untrusted orientation, both ways (0.5 and 2 times).
    """
    centre = triangles.mean(axis=1)
    radius = np.max(np.linalg.norm(triangles - centre[:, None, :], axis=2), axis=1)
    normal = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    steps = np.array([0.5, 1.0, 2.0, 4.0]) if oriented else np.array([0.5, 2.0, -0.5, -2.0])
    return centre[:, None, :] - (steps[None, :, None] * radius[:, None, None]) \
        * normal[:, None, :]
