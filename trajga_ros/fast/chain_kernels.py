"""
Compiled chain kernels: forward kinematics of covering spheres, clearance, the certificate.

The numpy reference is :mod:`trajga_ros.robot.chain.collision` and
:mod:`trajga_ros.robot.chain.certificate`; these compute the same distance vector (up to
rounding, or a lower bound of an entry where a link's bounding sphere already lies beyond
``cutoff``: a lower bound is all the certificate needs) and the same test. Lengths in metres,
angles in radians.

The distance vector of a configuration: per covering sphere its least distance to the
obstacles (``S`` entries), then per self pair of links their least sphere-sphere distance
(``P`` entries). Each link's bounding sphere comes first (a hierarchy): where it is at least
``cutoff`` from an obstacle (or from the other link's bounding sphere), that distance stands
for every sphere of the link, a lower bound.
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
          first: int, second: int, cutoff: float) -> float:
    """Least sphere-sphere distance of two links, clusters first (lower bounds >= cutoff)."""
    best = np.inf
    for c1 in range(link_clusters[first], link_clusters[first + 1]):
        for c2 in range(link_clusters[second], link_clusters[second + 1]):
            coarse = _gap(cluster_world, cluster_radii, c1, c2)
            if coarse >= min(cutoff, best):
                best = min(best, coarse)
                continue
            for a in range(cluster_start[c1], cluster_start[c1 + 1]):
                for b in range(cluster_start[c2], cluster_start[c2 + 1]):
                    d = _gap(world, radii, a, b)
                    if d < best:
                        best = d
    return best


@numba.njit(cache=True)
def distance_vector(q: np.ndarray, model: tuple, table: tuple, cutoff: float, prune: bool,
                    scratch: tuple, out: np.ndarray) -> float:
    """
    Write the distance vector of one configuration into ``out`` (S + P); return its minimum.

    Links' bounding spheres, then clusters' bounding spheres, then spheres: a coarse distance at
    least ``cutoff`` (with ``prune``, at least the least entry found so far) stands for the
    spheres below it, a lower bound. ``scratch``: frames and world positions.
    """
    (prismatic, axes, offsets, segment, local, radii, cluster_start, link_clusters,
     cluster_segment, cluster_local, cluster_radii, link_segment, link_local, link_radii,
     pairs) = model
    kinds, points, sizes, rotations = table
    rot, org, world, cluster_world, link_world = scratch
    frames(q, prismatic, axes, offsets, rot, org)
    _place(rot, org, segment, local, world)
    _place(rot, org, cluster_segment, cluster_local, cluster_world)
    _place(rot, org, link_segment, link_local, link_world)
    count = kinds.shape[0]
    spheres = radii.shape[0]
    least = np.inf
    for k in range(spheres):
        out[k] = np.inf
    for link in range(link_radii.shape[0]):
        for o in range(count):
            limit = min(cutoff, least) if prune else cutoff
            coarse = point_distance(link_world[link, 0], link_world[link, 1],
                                    link_world[link, 2], kinds[o], o, points, sizes,
                                    rotations) - link_radii[link]
            if coarse >= limit:
                for k in range(cluster_start[link_clusters[link]],
                               cluster_start[link_clusters[link + 1]]):
                    out[k] = min(out[k], coarse)
                least = min(least, coarse)
                continue
            for c in range(link_clusters[link], link_clusters[link + 1]):
                coarse = point_distance(cluster_world[c, 0], cluster_world[c, 1],
                                        cluster_world[c, 2], kinds[o], o, points, sizes,
                                        rotations) - cluster_radii[c]
                if coarse >= limit:
                    for k in range(cluster_start[c], cluster_start[c + 1]):
                        out[k] = min(out[k], coarse)
                    least = min(least, coarse)
                    continue
                for k in range(cluster_start[c], cluster_start[c + 1]):
                    d = point_distance(world[k, 0], world[k, 1], world[k, 2], kinds[o], o,
                                       points, sizes, rotations) - radii[k]
                    out[k] = min(out[k], d)
                    least = min(least, d)
    for p in range(pairs.shape[0]):
        first, second = pairs[p, 0], pairs[p, 1]
        limit = min(cutoff, least) if prune else cutoff
        best = _gap(link_world, link_radii, first, second)
        if best < limit:
            best = _pair(world, radii, cluster_world, cluster_radii, cluster_start,
                         link_clusters, first, second, limit)
        out[spheres + p] = best
        least = min(least, best)
    return least


@numba.njit(cache=True)
def _passes(fa: np.ndarray, fb: np.ndarray, dq: np.ndarray, levers: np.ndarray,
            clearance: float) -> bool:
    """``min(fa, fb) >= c`` and ``fa + fb - |dq| . levers > 2 c`` for every entry."""
    n = dq.shape[0]
    for e in range(fa.shape[0]):
        if fa[e] < clearance or fb[e] < clearance:
            return False
        motion = 0.0
        for i in range(n):
            motion += abs(dq[i]) * levers[i, e]
        if not fa[e] + fb[e] - motion > 2.0 * clearance:
            return False
    return True


@numba.njit(cache=True)
def _scratch(model: tuple, n: int) -> tuple:
    """Frames and world positions for :func:`distance_vector`."""
    radii, cluster_radii, link_radii = model[5], model[10], model[13]
    return (np.empty((n + 1, 3, 3)), np.empty((n + 1, 3)), np.empty((radii.shape[0], 3)),
            np.empty((cluster_radii.shape[0], 3)), np.empty((link_radii.shape[0], 3)))


@numba.njit(cache=True)
def _segment(qa: np.ndarray, qb: np.ndarray, fa: np.ndarray, fb: np.ndarray, model: tuple,
             table: tuple, levers: np.ndarray, clearance: float, cutoff: float,
             max_depth: int, scratch: tuple, stack_q: np.ndarray, stack_f: np.ndarray,
             left_q: np.ndarray, left_f: np.ndarray, dq: np.ndarray) -> bool:
    """
    Certify one segment by depth-first halving (the reference's test, module docstring).

    A stack of right ends: test ``[left, top]``; on success ``left = top`` and pop; on
    failure push the midpoint (refused when a midpoint breaks the clearance or the interval
    has been halved ``max_depth`` times).
    """
    n = qa.shape[0]
    left_q[:] = qa
    left_f[:] = fa
    stack_q[0, :] = qb
    stack_f[0, :] = fb
    level = np.zeros(max_depth + 2, dtype=np.int64)  # halvings of [left, stack[top]]
    top = 0
    while top >= 0:
        for i in range(n):
            dq[i] = stack_q[top, i] - left_q[i]
        if _passes(left_f, stack_f[top], dq, levers, clearance):
            left_q[:] = stack_q[top]
            left_f[:] = stack_f[top]
            top -= 1
            continue
        if level[top] >= max_depth:
            return False
        level[top] += 1  # the right half keeps this end
        level[top + 1] = level[top]
        for i in range(n):
            stack_q[top + 1, i] = 0.5 * (left_q[i] + stack_q[top, i])
        least = distance_vector(stack_q[top + 1], model, table, cutoff, False, scratch,
                                stack_f[top + 1])
        if least < clearance:
            return False
        top += 1
    return True


@numba.njit(cache=True)
def certify_paths(paths: np.ndarray, model: tuple, table: tuple, levers: np.ndarray,
                  clearance: float, cutoff: float, max_depth: int) -> np.ndarray:
    """
    Certify every segment of paths ``(m, steps + 1, n)``: ``(m, steps)`` bool.

    :param levers: ``(n, S + P)``: the sphere levers, then the self pairs'.
    """
    m, samples, n = paths.shape
    size = model[5].shape[0] + model[14].shape[0]
    out = np.zeros((m, samples - 1), dtype=np.bool_)
    scratch = _scratch(model, n)
    stack_q, stack_f = np.empty((max_depth + 2, n)), np.empty((max_depth + 2, size))
    left_q, left_f, dq = np.empty(n), np.empty(size), np.empty(n)
    values = np.empty((samples, size))
    least = np.empty(samples)
    for p in range(m):
        finite = True
        for s in range(samples):
            for i in range(n):
                if not math.isfinite(paths[p, s, i]):
                    finite = False
        if not finite:
            continue
        for s in range(samples):
            least[s] = distance_vector(paths[p, s], model, table, cutoff, False, scratch,
                                       values[s])
        for s in range(samples - 1):
            if least[s] < clearance or least[s + 1] < clearance:
                continue
            out[p, s] = _segment(paths[p, s], paths[p, s + 1], values[s], values[s + 1], model,
                                 table, levers, clearance, cutoff, max_depth, scratch, stack_q,
                                 stack_f, left_q, left_f, dq)
    return out


@numba.njit(cache=True)
def distances_many(q: np.ndarray, model: tuple, table: tuple, cutoff: float) -> np.ndarray:
    """Compute the distance vectors ``(m, S + P)`` of configurations ``(m, n)``."""
    m, n = q.shape
    out = np.empty((m, model[5].shape[0] + model[14].shape[0]))
    scratch = _scratch(model, n)
    for j in range(m):
        distance_vector(q[j], model, table, cutoff, False, scratch, out[j])
    return out


@numba.njit(cache=True)
def clearance_many(q: np.ndarray, model: tuple, table: tuple, cutoff: float) -> np.ndarray:
    """Compute the least entry of each configuration's distance vector, ``(m,)`` (pruned)."""
    m, n = q.shape
    out = np.empty(m)
    scratch = _scratch(model, n)
    values = np.empty(model[5].shape[0] + model[14].shape[0])
    for j in range(m):
        out[j] = distance_vector(q[j], model, table, cutoff, True, scratch, values)
    return out


def warm_up() -> None:
    """Compile (or load) the kernels with the argument types the chain robot passes."""
    one = np.zeros(1, dtype=np.int64)
    model = (np.zeros(1, dtype=np.bool_), np.array([[0.0, 0.0, 1.0]]), np.eye(4)[None], one,
             np.array([[0.5, 0.0, 0.0]]), np.array([0.1]), np.array([0, 1], dtype=np.int64),
             np.array([0, 1], dtype=np.int64), one, np.array([[0.5, 0.0, 0.0]]),
             np.array([0.1]), one, np.array([[0.5, 0.0, 0.0]]), np.array([0.1]),
             np.zeros((0, 2), dtype=np.int64))
    table = (one, np.array([[1.0, 1.0, 0.0]]), np.zeros((1, 3)), np.eye(3)[None])
    q = np.zeros((2, 1))
    distances_many(q, model, table, np.inf)
    clearance_many(q, model, table, np.inf)
    certify_paths(q[None], model, table, np.ones((1, 1)), 0.0, np.inf, 4)
