"""
The continuous certificate of straight joint-space segments (numpy reference).

Over ``q(t) = q_a + t (q_b - q_a)``, ``t in [0, 1]``, every entry ``f`` of the distance vector
(:mod:`.collision`: a sphere's distance to the obstacles, a self pair's sphere-sphere distance)
is 1-Lipschitz in the positions of the geometry it measures, and that geometry moves at most
``M`` (:func:`~trajga_ros.robot.chain.collision.motion_bounds`) over the segment, linearly
bounded in ``t``. So ``f(t) >= max(f_a - M t, f_b - M (1 - t))``, whose least value over
``[0, 1]`` is ``(f_a + f_b - M) / 2`` when the two cones meet inside, else ``min(f_a, f_b)``.
A segment is certified for clearance ``c`` when, for every entry, ``min(f_a, f_b) >= c`` and
``f_a + f_b - M > 2 c``. Otherwise it is halved (the midpoint evaluated) and each half is
certified in turn, up to :data:`MAX_DEPTH` halvings; a segment still refused then is not
certified (False): never optimistic.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from trajga_ros.robot.chain import collision
from trajga_ros.robot.chain.collision import SphereModel
from trajga_ros.robot.chain.model import ChainModel
from trajga_ros.robot.obstacles import Obstacles

FloatArray = NDArray[np.float64]

#: Halvings of a segment before the certificate gives up on it.
MAX_DEPTH = 12


def passes(fa: FloatArray, fb: FloatArray, motion: FloatArray, clearance: float) -> NDArray:
    """Apply the test of the module docstring over the last axis: ``(...)`` bool."""
    ends = np.minimum(fa, fb) >= clearance
    cones = fa + fb - motion > 2.0 * clearance
    return np.all(ends & cones, axis=-1)


def certify(model: ChainModel, spheres: SphereModel, q_path: FloatArray,
            obstacles: Obstacles, clearance: float, max_depth: int = MAX_DEPTH) -> NDArray:
    """
    Certify every segment of paths ``(..., steps + 1, n)``: ``(..., steps)`` bool.

    Breadth first: all segments of a level are tested (and their midpoints evaluated) at once.
    """
    q_path = np.asarray(q_path, dtype=float)
    n = q_path.shape[-1]
    batch = q_path.shape[:-2]
    steps = q_path.shape[-2] - 1
    flat = q_path.reshape(-1, steps + 1, n)
    if flat.shape[0] == 0 or steps < 1:
        return np.zeros(batch + (max(steps, 0),), dtype=bool)
    values = collision.distances(model, spheres, flat, obstacles)
    qa = flat[:, :-1].reshape(-1, n)
    qb = flat[:, 1:].reshape(-1, n)
    fa = values[:, :-1].reshape(qa.shape[0], -1)
    fb = values[:, 1:].reshape(qa.shape[0], -1)
    result = np.ones(qa.shape[0], dtype=bool)
    owner = np.arange(qa.shape[0])
    finite = np.all(np.isfinite(qa), axis=1) & np.all(np.isfinite(qb), axis=1)
    result[~finite] = False
    keep = finite & (np.min(fa, axis=1) >= clearance) & (np.min(fb, axis=1) >= clearance)
    result[~keep] = False
    owner, qa, qb, fa, fb = owner[keep], qa[keep], qb[keep], fa[keep], fb[keep]
    for depth in range(max_depth + 1):
        if not len(owner):
            break
        ok = passes(fa, fb, collision.motion_bounds(spheres, qb - qa), clearance)
        owner, qa, qb, fa, fb = owner[~ok], qa[~ok], qb[~ok], fa[~ok], fb[~ok]
        if depth == max_depth:
            result[owner] = False
            break
        middle = 0.5 * (qa + qb)
        fm = collision.distances(model, spheres, middle, obstacles)
        # A midpoint inside the clearance refutes its segment (a true violation, not a doubt).
        bad = np.min(fm, axis=1) < clearance
        result[owner[bad]] = False
        alive = ~bad & result[owner]
        owner, qa, qb, fa, fb, middle, fm = (x[alive] for x in (owner, qa, qb, fa, fb, middle,
                                                                 fm))
        owner = np.concatenate([owner, owner])
        qa, qb = np.concatenate([qa, middle]), np.concatenate([middle, qb])
        fa, fb = np.concatenate([fa, fm]), np.concatenate([fm, fb])
        # A segment already refused through its other half needs no more work.
        alive = result[owner]
        owner, qa, qb, fa, fb = owner[alive], qa[alive], qb[alive], fa[alive], fb[alive]
    return result.reshape(batch + (steps,))


def span_ends(refused: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """
    Keep, per path of ``(..., steps)``, only its first and last refused segment.

    A span certificate tests from each end up to its first refused segment; the False entries
    between may be untested, so only those two are known refusals.
    """
    flat = refused.reshape(-1, refused.shape[-1])
    keep = np.zeros_like(flat)
    rows = np.flatnonzero(flat.any(axis=1))
    if len(rows):
        first = flat[rows].argmax(axis=1)
        last = flat.shape[1] - 1 - flat[rows][:, ::-1].argmax(axis=1)
        keep[rows, first] = True
        keep[rows, last] = True
    return keep.reshape(refused.shape)
