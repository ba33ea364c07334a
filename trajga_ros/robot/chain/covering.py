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

**Fit.** Candidate centres lie inside the solid (a grid over the element's box and points
stepped inward from the surface along the normals); a candidate ``p`` can take triangle ``t`` at
excess ``e(p, t) = max_v |p - v| - d(p)``. For a target excess ``eps`` a greedy set cover picks
centres until every triangle is taken (the one taking most of those left, each time); the
smallest ``eps`` of :data:`EXCESS_LADDER` that needs at most ``max_spheres`` spheres wins, then
each triangle goes to its chosen sphere of least excess and each radius shrinks to hold exactly
its triangles.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from trajga_ros.robot.chain import meshes
from trajga_ros.robot.chain.urdf import Geometry

FloatArray = NDArray[np.float64]

#: Target excesses (m) tried in turn, smallest first.
EXCESS_LADDER = (0.0005, 0.001, 0.0015, 0.002, 0.0025, 0.003, 0.004, 0.005, 0.006, 0.008,
                 0.01, 0.015, 0.02, 0.03, 0.05)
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


def cover_element(geometry: Geometry, max_spheres: int = 32, edge: float = 0.01,
                  target: float = 0.0, seed: int = 0) -> Covering:
    """
    Cover one collision element in its link's frame (module docstring).

    :param max_spheres: spheres allowed for the element.
    :param target: excess (m) good enough: no smaller one of the ladder is tried.
    :param edge: longest triangle edge (m) after subdivision.
    :param seed: of the subsample of candidate centres.
    """
    if geometry.kind == 'sphere':
        return Covering(geometry.origin[None, :3, 3].copy(), np.array([geometry.size[0]]), 0.0)
    if geometry.kind == 'cylinder' and geometry.size[1] >= 2.0 * geometry.size[0]:
        return cover_rod(geometry, max_spheres, target)
    original = meshes.element_triangles(geometry)
    oriented = geometry.kind != 'mesh' or meshes.consistent(original)
    extent = np.ptp(original.reshape(-1, 3), axis=0)
    edge = max(edge, float(np.sqrt(_area(original) / 20000.0)))  # at most ~40000 triangles
    triangles = meshes.subdivide(original, edge)
    rng = np.random.default_rng(seed)
    candidates = _candidates(original, triangles, extent, rng, oriented)
    limit = int(np.clip(2e7 / len(triangles), 300, 2000))
    if len(candidates) > limit:
        candidates = candidates[rng.choice(len(candidates), limit, replace=False)]
    depth = meshes.signed_depth(candidates, original, oriented)
    candidates, depth = candidates[depth > 0], depth[depth > 0]
    excess = _excess(candidates, depth, triangles)
    vertices, faces = np.unique(triangles.reshape(-1, 3), axis=0, return_inverse=True)
    faces = faces.reshape(-1, 3)
    # Each triangle's own candidate: at twice its circumradius inward from its centre (excess
    # about a quarter of that radius on a flat surface), for those the others leave (only
    # those whose best shared candidate is above the ladder's first step can be left).
    own = _own_candidates(triangles, oriented)
    own_depth = np.full(len(own), -np.inf)
    needy = excess.min(axis=0, initial=np.inf) > EXCESS_LADDER[0]
    own_depth[needy] = meshes.signed_depth(own[needy], original, oriented)
    best = None
    low = int(np.searchsorted(EXCESS_LADDER, target - 1e-12))
    high = len(EXCESS_LADDER) - 1
    while low <= high:  # the smallest excess of the ladder within the budget (bisection)
        middle = (low + high) // 2
        picked = _cover(excess, own, own_depth, vertices, faces, candidates,
                        EXCESS_LADDER[middle], max_spheres)
        if picked is not None:
            best, high = picked, middle - 1
        else:
            low = middle + 1
    if best is None:
        best = _cover(excess, own, own_depth, vertices, faces, candidates, np.inf, None)
    centers, owners = np.array(best[0]), best[1]
    radii = np.array([_exact_need(center, triangles[mine]) for center, mine in
                      zip(centers, owners)]) + ROUNDING
    bounds = radii - meshes.signed_depth(centers, original, oriented)
    return Covering(centers, radii, float(np.max(bounds)))


def _excess(candidates: FloatArray, depth: FloatArray, triangles: FloatArray) -> NDArray:
    """Excess ``e(p, t)`` (m, float32) of every candidate for every triangle, ``(p, t)``."""
    vertices, faces = np.unique(triangles.reshape(-1, 3), axis=0, return_inverse=True)
    return _need(candidates, vertices, faces.reshape(-1, 3)) \
        - depth[:, None].astype(np.float32)


def _own_candidates(triangles: FloatArray, oriented: bool) -> FloatArray:
    """Place a centre per triangle, stepped inward (outward normals) by twice its circumradius."""
    centre = triangles.mean(axis=1)
    radius = np.max(np.linalg.norm(triangles - centre[:, None, :], axis=2), axis=1)
    normal = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    if not oriented:
        return centre
    return centre - 2.0 * radius[:, None] * normal


def _cover(excess: NDArray, own: FloatArray, own_depth: FloatArray, vertices: FloatArray,
           faces: NDArray[np.int64], candidates: FloatArray, eps: float,
           budget: int | None) -> tuple[list[FloatArray], list[NDArray[np.bool_]]] | None:
    """
    Centres and the triangles each holds, covering every triangle within excess ``eps``.

    First the shared candidates (greedy), then each triangle left to its own candidate when
    that is within ``eps`` (greedy among those of the triangles left), else to a sphere at its
    own centre. None when more than ``budget`` spheres are needed.
    """
    count = len(faces)
    limit = budget if budget is not None else count
    chosen, owners = [], []
    left = np.ones(count, dtype=bool)
    if len(candidates):
        rows = _greedy(excess <= eps, limit)
        if rows is None:
            return None
        if rows:
            owner = np.argmin(np.where(excess[rows] <= eps, excess[rows], np.inf), axis=0)
            covered = np.any(excess[rows] <= eps, axis=0)
            for k, row in enumerate(rows):
                mine = covered & (owner == k)
                if mine.any():
                    chosen.append(candidates[row])
                    owners.append(mine)
            left = ~covered
    rest = np.flatnonzero(left)
    if len(rest) > 4000:
        return None  # the shared candidates leave too much: not within a small budget
    if len(rest):
        own_excess = _need(own[rest], vertices, faces[rest]) - own_depth[rest, None]
        rows = _greedy(own_excess <= eps, limit - len(chosen))
        if rows is None:
            return None
        for row in rows:
            mine = np.zeros(count, dtype=bool)
            mine[rest[own_excess[row] <= eps]] = True
            mine &= left
            if mine.any():
                chosen.append(own[rest[row]])
                owners.append(mine)
                left &= ~mine
    # Still left (a triangle whose own centre is too shallow): a sphere at its centroid.
    for index in np.flatnonzero(left):
        if len(chosen) >= limit:
            return None
        mine = np.zeros(count, dtype=bool)
        mine[index] = True
        chosen.append(faces_centre(vertices, faces[index]))
        owners.append(mine)
    return chosen, owners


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


def faces_centre(vertices: FloatArray, face: NDArray[np.int64]) -> FloatArray:
    """Return the centroid (m) of one triangle."""
    return vertices[face].mean(axis=0)


def _area(triangles: FloatArray) -> float:
    cross = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    return float(np.sum(np.linalg.norm(cross, axis=1)) / 2.0)


def _candidates(original: FloatArray, triangles: FloatArray, extent: FloatArray,
                rng: np.random.Generator, oriented: bool) -> FloatArray:
    """
    Candidate centres: a coarse grid over the element's box, and near-medial points.

    A near-medial point is ``s - t n`` (``s`` on the surface, ``n`` its outward normal) whose
    depth is at least ``0.7 t``: nearly the largest ball inside touching the surface at ``s``.
    """
    low = original.reshape(-1, 3).min(axis=0)
    step = max(float(extent.max()) / 12.0, 1e-6)
    counts = [max(1, int(np.ceil(extent[i] / step))) for i in range(3)]
    axes = [low[i] + (np.arange(counts[i]) + 0.5) * (extent[i] / counts[i]) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing='ij'), axis=-1).reshape(-1, 3)
    picked = triangles[rng.choice(len(triangles), min(800, len(triangles)), replace=False)]
    normal = np.cross(picked[:, 1] - picked[:, 0], picked[:, 2] - picked[:, 0])
    normal /= np.maximum(np.linalg.norm(normal, axis=1, keepdims=True), 1e-300)
    if not oriented:  # normals of either sign
        normal = np.concatenate([normal, -normal])
        picked = np.concatenate([picked, picked])
    steps = np.geomspace(0.0003, max(float(extent.max()) / 2.0, 0.001), 24)
    inward = picked.mean(axis=1)[:, None, :] - steps[None, :, None] * normal[:, None, :]
    inward = inward.reshape(-1, 3)
    depth = meshes.signed_depth(inward, original, oriented)
    medial = inward[depth >= 0.7 * np.tile(steps, len(picked))]
    return np.concatenate([grid, medial])


def _need(candidates: FloatArray, vertices: FloatArray, faces: NDArray[np.int64]) -> NDArray:
    """Radius (m, float32) a sphere at each candidate needs for each triangle, ``(p, t)``."""
    distance = np.sqrt(np.sum((candidates[:, None, :] - vertices[None, :, :]) ** 2,
                              axis=-1)).astype(np.float32)
    return np.maximum(np.maximum(distance[:, faces[:, 0]], distance[:, faces[:, 1]]),
                      distance[:, faces[:, 2]])


def _exact_need(center: FloatArray, triangles: FloatArray) -> float:
    """Radius (m, float64) that holds every vertex of ``triangles`` around ``center``."""
    return float(np.max(np.linalg.norm(triangles.reshape(-1, 3) - center, axis=1)))


def _greedy(covers: NDArray[np.bool_], budget: int, partial: bool = True) -> list[int] | None:
    """
    Greedy set cover: candidate rows until every coverable column is covered.

    :param partial: columns no row covers are left (True), or make it fail (False).
    :return: the chosen rows, or None when more than ``budget`` are needed (or a column cannot
        be covered and not ``partial``).
    """
    coverable = covers.any(axis=0)
    if not partial and not np.all(coverable):
        return None
    uncovered = coverable.copy()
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
