"""
Compiled geometry of a chain's covering: frames, sphere centres, the distance vector.

The numpy reference is :mod:`trajga_ros.robot.chain.collision`: these compute the same distance
vector (up to rounding, or a lower bound of an entry where a bounding sphere already lies beyond
the cutoff: a lower bound is all the certificate, :mod:`trajga_ros.fast.chain_kernels`, needs).
Lengths in metres, angles in radians.

The distance vector of a configuration: per covering sphere its least distance to the
obstacles (``S`` entries), then per self pair of links their least sphere-sphere distance
(``P`` entries). Each link's bounding sphere comes first (a hierarchy): where it is at least
the link's cutoff from an obstacle (or from the other link's bounding sphere, the pair's
cutoff), that distance stands for every sphere of the link, a lower bound; then the clusters'
bounding spheres likewise. A link's clusters and spheres are placed only when needed.
"""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True)
def frames(q: np.ndarray, prismatic: np.ndarray, axes: np.ndarray, offsets: np.ndarray,
           rot: np.ndarray, org: np.ndarray) -> None:
    """Segment frames of one configuration into ``rot`` (n+1, 3, 3), ``org`` (n+1, 3)."""
    n = q.shape[0]
    for a in range(3):
        for b in range(3):
            rot[0, a, b] = 1.0 if a == b else 0.0
        org[0, a] = 0.0
    jr = np.empty((3, 3))
    m = np.empty((3, 3))
    for i in range(n):
        # joint frame: F_{i-1} P_i
        for a in range(3):
            for b in range(3):
                s = 0.0
                for c in range(3):
                    s += rot[i, a, c] * offsets[i, c, b]
                jr[a, b] = s
            s = org[i, a]
            for c in range(3):
                s += rot[i, a, c] * offsets[i, c, 3]
            org[i + 1, a] = s
        x, y, z = axes[i, 0], axes[i, 1], axes[i, 2]
        if prismatic[i]:
            for a in range(3):
                org[i + 1, a] += (jr[a, 0] * x + jr[a, 1] * y + jr[a, 2] * z) * q[i]
                for b in range(3):
                    rot[i + 1, a, b] = jr[a, b]
        else:
            s, c1 = math.sin(q[i]), 1.0 - math.cos(q[i])
            # Rodrigues: I + s K + (1 - cos) K^2
            m[0, 0] = 1.0 + c1 * (-(y * y) - z * z)
            m[0, 1] = -s * z + c1 * x * y
            m[0, 2] = s * y + c1 * x * z
            m[1, 0] = s * z + c1 * x * y
            m[1, 1] = 1.0 + c1 * (-(x * x) - z * z)
            m[1, 2] = -s * x + c1 * y * z
            m[2, 0] = -s * y + c1 * x * z
            m[2, 1] = s * x + c1 * y * z
            m[2, 2] = 1.0 + c1 * (-(x * x) - y * y)
            for a in range(3):
                for b in range(3):
                    rot[i + 1, a, b] = jr[a, 0] * m[0, b] + jr[a, 1] * m[1, b] + jr[a, 2] * m[2, b]


@numba.njit(cache=True)
def _place(rot: np.ndarray, org: np.ndarray, segment: np.ndarray, local: np.ndarray,
           out: np.ndarray) -> None:
    """World positions of points ``local`` (k, 3) rigid in segments ``segment`` (k,)."""
    for k in range(local.shape[0]):
        s = segment[k] + 1
        for a in range(3):
            out[k, a] = (org[s, a] + rot[s, a, 0] * local[k, 0] + rot[s, a, 1] * local[k, 1]
                         + rot[s, a, 2] * local[k, 2])


@numba.njit(cache=True)
def point_distance(x: float, y: float, z: float, kind: int, o: int, points: np.ndarray,
                   sizes: np.ndarray, rotations: np.ndarray) -> float:
    """
    Signed distance from a point to obstacle ``o`` of a packed table (then minus a radius).

    ``kind`` 0 point or sphere (``sizes[o, 0]`` its radius), 1 box (half sizes), 2 cylinder
    (``sizes[o, 0]`` radius, ``sizes[o, 1]`` half length).
    """
    dx, dy, dz = x - points[o, 0], y - points[o, 1], z - points[o, 2]
    if kind == 0:
        return math.sqrt(dx * dx + dy * dy + dz * dz) - sizes[o, 0]
    lx = rotations[o, 0, 0] * dx + rotations[o, 1, 0] * dy + rotations[o, 2, 0] * dz
    ly = rotations[o, 0, 1] * dx + rotations[o, 1, 1] * dy + rotations[o, 2, 1] * dz
    lz = rotations[o, 0, 2] * dx + rotations[o, 1, 2] * dy + rotations[o, 2, 2] * dz
    if kind == 1:
        ux, uy, uz = abs(lx) - sizes[o, 0], abs(ly) - sizes[o, 1], abs(lz) - sizes[o, 2]
        outside = math.sqrt(max(ux, 0.0) ** 2 + max(uy, 0.0) ** 2 + max(uz, 0.0) ** 2)
        return outside + min(max(ux, max(uy, uz)), 0.0)
    ur = math.sqrt(lx * lx + ly * ly) - sizes[o, 0]
    uz = abs(lz) - sizes[o, 1]
    outside = math.sqrt(max(ur, 0.0) ** 2 + max(uz, 0.0) ** 2)
    return outside + min(max(ur, uz), 0.0)


@numba.njit(cache=True)
def _gap(world: np.ndarray, radii: np.ndarray, a: int, b: int) -> float:
    """Distance (m) between balls ``a`` and ``b`` of one table (negative on overlap)."""
    dx, dy, dz = world[a, 0] - world[b, 0], world[a, 1] - world[b, 1], world[a, 2] - world[b, 2]
    return math.sqrt(dx * dx + dy * dy + dz * dz) - radii[a] - radii[b]


@numba.njit(cache=True)
def _pair(world: np.ndarray, radii: np.ndarray, cluster_world: np.ndarray,
          cluster_radii: np.ndarray, cluster_start: np.ndarray, link_clusters: np.ndarray,
          first: int, second: int, cutoff: float, stop: float, bounds: np.ndarray,
          bound_radii: np.ndarray, near: np.ndarray) -> float:
    """
    Least sphere-sphere distance of two links, clusters first (lower bounds >= cutoff).

    Each link's clusters are held against the other link's bounding sphere (``bounds`` (L, 3)
    centres, ``bound_radii`` (L,)), the clusters near it against each other, then sphere by
    sphere: a gap at least the cutoff or the best found stands for what it bounds. Returned as
    soon as a distance under ``stop`` is found (then only an upper bound of it). ``near``:
    room for one link's clusters.
    """
    best = np.inf
    count = 0
    for c2 in range(link_clusters[second], link_clusters[second + 1]):
        coarse = _between(cluster_world, cluster_radii, c2, bounds, bound_radii, first)
        if coarse >= cutoff:
            best = min(best, coarse)
        else:
            near[count] = c2
            count += 1
    for c1 in range(link_clusters[first], link_clusters[first + 1]):
        coarse = _between(cluster_world, cluster_radii, c1, bounds, bound_radii, second)
        if coarse >= min(cutoff, best):
            best = min(best, coarse)
            continue
        for j in range(count):
            c2 = near[j]
            coarse = _gap(cluster_world, cluster_radii, c1, c2)
            if coarse >= min(cutoff, best):
                best = min(best, coarse)
                continue
            for a in range(cluster_start[c1], cluster_start[c1 + 1]):
                for b in range(cluster_start[c2], cluster_start[c2 + 1]):
                    d = _gap(world, radii, a, b)
                    if d < best:
                        best = d
                        if best < stop:
                            return best
    return best


@numba.njit(cache=True)
def _between(world: np.ndarray, radii: np.ndarray, a: int, other: np.ndarray,
             other_radii: np.ndarray, b: int) -> float:
    """Distance (m) between ball ``a`` of one table and ball ``b`` of another."""
    dx, dy, dz = world[a, 0] - other[b, 0], world[a, 1] - other[b, 1], world[a, 2] - other[b, 2]
    return math.sqrt(dx * dx + dy * dy + dz * dz) - radii[a] - other_radii[b]


@numba.njit(cache=True)
def _place_link(rot: np.ndarray, org: np.ndarray, model: tuple, link: int, world: np.ndarray,
                cluster_world: np.ndarray) -> None:
    """World centres of one link's spheres and clusters (into the :func:`scratch` tables)."""
    segment, local, cluster_start, link_clusters = model[3], model[4], model[6], model[7]
    cluster_segment, cluster_local = model[8], model[9]
    for c in range(link_clusters[link], link_clusters[link + 1]):
        s = cluster_segment[c] + 1
        for a in range(3):
            cluster_world[c, a] = (org[s, a] + rot[s, a, 0] * cluster_local[c, 0]
                                   + rot[s, a, 1] * cluster_local[c, 1]
                                   + rot[s, a, 2] * cluster_local[c, 2])
        for k in range(cluster_start[c], cluster_start[c + 1]):
            s = segment[k] + 1
            for a in range(3):
                world[k, a] = (org[s, a] + rot[s, a, 0] * local[k, 0]
                               + rot[s, a, 1] * local[k, 1] + rot[s, a, 2] * local[k, 2])


@numba.njit(cache=True)
def distance_vector(q: np.ndarray, model: tuple, table: tuple, link_cut: np.ndarray,
                    pair_cut: np.ndarray, prune: bool, scratch: tuple, out: np.ndarray,
                    stop: float = -np.inf) -> float:
    """
    Write the distance vector of one configuration into ``out`` (S + P); return its minimum.

    With ``stop``: return as soon as an entry under ``stop`` (m) is found, ``out`` unfinished
    (the return value is then under ``stop``, an upper bound of the minimum).

    Links' bounding spheres, then clusters' bounding spheres, then spheres: a coarse distance at
    least the link's cutoff ``link_cut`` (L,) or the pair's ``pair_cut`` (P,) (with ``prune``,
    at least the least entry found so far) stands for the spheres below it, a lower bound.
    ``scratch``: :func:`scratch`.
    """
    (prismatic, axes, offsets, segment, local, radii, cluster_start, link_clusters,
     cluster_segment, cluster_local, cluster_radii, link_segment, link_local, link_radii,
     pairs) = model
    kinds, points, sizes, rotations = table
    rot, org, world, cluster_world, link_world, placed, link_floor, cluster_floor = scratch[:8]
    frames(q, prismatic, axes, offsets, rot, org)
    _place(rot, org, link_segment, link_local, link_world)
    count = kinds.shape[0]
    spheres = radii.shape[0]
    least = np.inf
    placed[:] = False  # a link's clusters and spheres are placed when first needed
    link_floor[:] = np.inf  # the coarse distances standing for a link's (cluster's) spheres
    cluster_floor[:] = np.inf
    out[:spheres] = np.inf
    for link in range(link_radii.shape[0]):
        for o in range(count):
            limit = min(link_cut[link], least) if prune else link_cut[link]
            coarse = point_distance(link_world[link, 0], link_world[link, 1],
                                    link_world[link, 2], kinds[o], o, points, sizes,
                                    rotations) - link_radii[link]
            if coarse >= limit:
                link_floor[link] = min(link_floor[link], coarse)
                least = min(least, coarse)
                continue
            if not placed[link]:
                _place_link(rot, org, model, link, world, cluster_world)
                placed[link] = True
            for c in range(link_clusters[link], link_clusters[link + 1]):
                coarse = point_distance(cluster_world[c, 0], cluster_world[c, 1],
                                        cluster_world[c, 2], kinds[o], o, points, sizes,
                                        rotations) - cluster_radii[c]
                if coarse >= limit:
                    cluster_floor[c] = min(cluster_floor[c], coarse)
                    least = min(least, coarse)
                    continue
                for k in range(cluster_start[c], cluster_start[c + 1]):
                    d = point_distance(world[k, 0], world[k, 1], world[k, 2], kinds[o], o,
                                       points, sizes, rotations) - radii[k]
                    out[k] = min(out[k], d)
                    least = min(least, d)
                    if d < stop:
                        return d
    for link in range(link_radii.shape[0]):
        for c in range(link_clusters[link], link_clusters[link + 1]):
            floor = min(link_floor[link], cluster_floor[c])
            for k in range(cluster_start[c], cluster_start[c + 1]):
                out[k] = min(out[k], floor)
    for p in range(pairs.shape[0]):
        first, second = pairs[p, 0], pairs[p, 1]
        limit = min(pair_cut[p], least) if prune else pair_cut[p]
        best = _gap(link_world, link_radii, first, second)
        if best < limit:
            for link in (first, second):
                if not placed[link]:
                    _place_link(rot, org, model, link, world, cluster_world)
                    placed[link] = True
            best = _pair(world, radii, cluster_world, cluster_radii, cluster_start,
                         link_clusters, first, second, limit, stop, link_world, link_radii,
                         scratch[8])
        out[spheres + p] = best
        least = min(least, best)
        if best < stop:
            return best
    return least


@numba.njit(cache=True)
def scratch(model: tuple, n: int) -> tuple:
    """Frames, world positions, flags and floors for :func:`distance_vector`."""
    radii, cluster_radii, link_radii = model[5], model[10], model[13]
    links, clusters = link_radii.shape[0], cluster_radii.shape[0]
    most = np.max(np.diff(model[7])) if links else 0  # clusters of the largest link
    return (np.empty((n + 1, 3, 3)), np.empty((n + 1, 3)), np.empty((radii.shape[0], 3)),
            np.empty((clusters, 3)), np.empty((links, 3)), np.zeros(links, np.bool_),
            np.empty(links), np.empty(clusters), np.empty(most, np.int64))


@numba.njit(cache=True)
def entries(q: np.ndarray, active: np.ndarray, count: int, model: tuple, table: tuple,
            scratch: tuple, out: np.ndarray, stop: float, pair_cut: np.ndarray) -> float:
    """
    Entries ``active[:count]`` of the distance vector at ``q`` into ``out``; their least.

    The other entries of ``out`` are left as they are. A sphere's entry is its least distance
    to every obstacle (exact); a self pair's the least over its sphere pairs, clusters whose gap
    is at least ``pair_cut[e]`` (or the best found) standing for their spheres (a lower bound).
    Returned as soon as an entry under ``stop`` is found.
    """
    (prismatic, axes, offsets, segment, local, radii, cluster_start, link_clusters,
     _, _, cluster_radii, link_segment, link_local, link_radii, pairs) = model
    kinds, points, sizes, rotations = table
    rot, org, world, cluster_world, link_world = scratch[:5]
    frames(q, prismatic, axes, offsets, rot, org)
    spheres = radii.shape[0]
    least = np.inf
    for j in range(count):
        e = active[j]
        if e < spheres:
            s = segment[e] + 1
            x = org[s, 0] + rot[s, 0, 0] * local[e, 0] + rot[s, 0, 1] * local[e, 1] \
                + rot[s, 0, 2] * local[e, 2]
            y = org[s, 1] + rot[s, 1, 0] * local[e, 0] + rot[s, 1, 1] * local[e, 1] \
                + rot[s, 1, 2] * local[e, 2]
            z = org[s, 2] + rot[s, 2, 0] * local[e, 0] + rot[s, 2, 1] * local[e, 1] \
                + rot[s, 2, 2] * local[e, 2]
            value = np.inf
            for o in range(kinds.shape[0]):
                value = min(value, point_distance(x, y, z, kinds[o], o, points, sizes,
                                                  rotations) - radii[e])
                if value < stop:
                    return value
        else:
            first, second = pairs[e - spheres, 0], pairs[e - spheres, 1]
            _place_link(rot, org, model, first, world, cluster_world)
            _place_link(rot, org, model, second, world, cluster_world)
            for link in (first, second):
                t = link_segment[link] + 1
                for i in range(3):
                    link_world[link, i] = (org[t, i] + rot[t, i, 0] * link_local[link, 0]
                                           + rot[t, i, 1] * link_local[link, 1]
                                           + rot[t, i, 2] * link_local[link, 2])
            value = _pair(world, radii, cluster_world, cluster_radii, cluster_start,
                          link_clusters, first, second, pair_cut[e], stop, link_world,
                          link_radii, scratch[8])
        out[e] = value
        least = min(least, value)
        if value < stop:
            return value
    return least
