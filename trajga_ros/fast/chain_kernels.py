"""
Compiled continuous certificate of chain paths, and the batch distance queries.

The numpy reference is :mod:`trajga_ros.robot.chain.certificate` (the test of its docstring:
per entry of the distance vector, :mod:`trajga_ros.fast.chain_geometry`, ``min(f_a, f_b) >= c``
and ``f_a + f_b - M > 2 c`` with ``M`` the entry's motion bound); these give its verdicts (up
to rounding), or refuse more where an entry is a lower bound, never certify more. Lengths in
metres, angles in radians.

Work saved against the reference, none of it optimistic:

- the samples' distance vectors are computed once and shared by their two segments, and stop
  at the first entry under the clearance (such a sample refutes both its segments);
- a halving evaluates and tests only the entries still in doubt (an entry that passes over an
  interval passes over every part of it: with exact values ``f_m >= max(f_a, f_b) - M / 2``);
- with the adaptive cutoff, a sample's entries are refined only while they could fail: a link's
  (pair's) coarse value at least ``c + M`` (``M`` its motion bound over the sample's two
  segments) passes the test whatever the other end holds (``f_a + f_b - M >= f_b + SLACK``),
  so the verdicts are the exact ones; the cutoff follows ``M`` up to :data:`CAP` only (a
  longer segment is halved anyway, and finer values at its ends cost more than they save);
- ``span``: a path is certified from its start forward and from its goal backward, each
  stopping at its first refuted segment (the ones between are not certified: False).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from trajga_ros.fast.chain_geometry import distance_vector, entries, point_distance, scratch

__all__ = ['certify_paths', 'clearance_many', 'distances_many', 'point_distance', 'warm_up']

#: Relative and absolute (m) slack of the adaptive cutoffs, against rounding.
SLACK = 1e-9
#: Largest motion bound (m) an adaptive cutoff follows: beyond it a segment is halved anyway,
#: and finer values at its ends cost more than the halvings they save.
CAP = 0.05
#: Share of the entries in doubt beyond which a halving evaluates the whole distance vector.
DENSE = 0.125


@numba.njit(cache=True)
def _segment(qa: np.ndarray, qb: np.ndarray, fa: np.ndarray, fb: np.ndarray, model: tuple,
             table: tuple, levers: np.ndarray, link_levers: np.ndarray, clearance: float,
             cutoff: float, adaptive: bool, max_depth: int, space: tuple, work: tuple) -> bool:
    """
    Certify one segment by depth-first halving, entry by entry (module docstring).

    A stack of right ends, each with the entries still in doubt over ``[left, end]``: the
    entries that pass the test there hold on every part of it, so a halving evaluates and
    tests only the entries that failed (:func:`entries`; the whole vector through the
    hierarchy, :func:`distance_vector`, when more than :data:`DENSE` of them are in doubt).
    Refused when an end breaks the clearance or the interval has been halved ``max_depth``
    times. ``space``: as :func:`certify_paths` makes it.
    """
    stack_q, stack_f, active, count, level, left_q, left_f, dq, cut = work
    link_cut, pair_cut, scratch = space[0], space[1], space[3]
    n, size = qa.shape[0], fa.shape[0]
    left_q[:] = qa
    left_f[:] = fa
    stack_q[0, :] = qb
    stack_f[0, :] = fb
    for e in range(size):
        active[0, e] = e
    count[0] = size
    level[0] = 0
    top = 0
    while top >= 0:
        for i in range(n):
            dq[i] = abs(stack_q[top, i] - left_q[i])
        doubt = 0
        for j in range(count[top]):
            e = active[top, j]
            a, b = left_f[e], stack_f[top, e]
            if a < clearance or b < clearance:
                return False
            motion = 0.0
            for i in range(n):
                motion += dq[i] * levers[i, e]
            if not a + b - motion > 2.0 * clearance:
                active[top, doubt] = e
                doubt += 1
        if doubt == 0:
            top -= 1
            left_q[:] = stack_q[top + 1]
            if top >= 0:  # the entries [left, stack[top]] still doubts, valid at stack[top + 1]
                for j in range(count[top]):
                    left_f[active[top, j]] = stack_f[top + 1, active[top, j]]
            continue
        if level[top] >= max_depth:
            return False
        count[top] = doubt
        level[top] += 1  # the right half keeps this end
        level[top + 1] = level[top]
        count[top + 1] = doubt
        active[top + 1, :doubt] = active[top, :doubt]
        for i in range(n):
            stack_q[top + 1, i] = 0.5 * (left_q[i] + stack_q[top, i])
        # A pair's value at the midpoint need be no finer than what passes both halves.
        for j in range(doubt):
            e = active[top, j]
            motion = 0.0
            for i in range(n):
                motion += 0.5 * dq[i] * levers[i, e]
            cut[e] = clearance + min(motion, CAP) * (1.0 + SLACK) + SLACK
        top += 1
        if doubt > DENSE * size:
            link_cut[:] = 0.0
            pair_cut[:] = 0.0
            _cutoffs(dq, 0.5, levers, link_levers, clearance, cutoff, adaptive, link_cut,
                     pair_cut)
            if distance_vector(stack_q[top], model, table, link_cut, pair_cut, False, scratch,
                               stack_f[top], clearance) < clearance:
                return False
        elif entries(stack_q[top], active[top], doubt, model, table, scratch, stack_f[top],
                     clearance, cut) < clearance:
            return False
    return True


@numba.njit(cache=True)
def _cutoffs(dq: np.ndarray, share: float, levers: np.ndarray, link_levers: np.ndarray,
             clearance: float, cutoff: float, adaptive: bool, link_cut: np.ndarray,
             pair_cut: np.ndarray) -> None:
    """
    Raise the cutoffs to ``c + M`` (adaptive), ``M`` the motion bound of ``share * dq``.

    ``dq`` (n,) the joint motions' magnitudes; fixed cutoffs are ``cutoff`` everywhere.
    """
    n, links, pairs = dq.shape[0], link_levers.shape[1], pair_cut.shape[0]
    spheres = levers.shape[1] - pairs
    if not adaptive:
        link_cut[:] = cutoff
        pair_cut[:] = cutoff
        return
    for link in range(links):
        motion = 0.0
        for i in range(n):
            motion += share * dq[i] * link_levers[i, link]
        link_cut[link] = max(link_cut[link], clearance + min(motion, CAP) * (1.0 + SLACK)
                             + SLACK)
    for p in range(pairs):
        motion = 0.0
        for i in range(n):
            motion += share * dq[i] * levers[i, spheres + p]
        pair_cut[p] = max(pair_cut[p], clearance + min(motion, CAP) * (1.0 + SLACK) + SLACK)


@numba.njit(cache=True)
def _sample(path: np.ndarray, s: int, model: tuple, table: tuple, levers: np.ndarray,
            link_levers: np.ndarray, clearance: float, cutoff: float, adaptive: bool,
            space: tuple, values: np.ndarray, least: np.ndarray, done: np.ndarray) -> None:
    """Distance vector of sample ``s`` of ``path`` into ``values[s]``, once (module docstring)."""
    if done[s]:
        return
    link_cut, pair_cut, dq = space[0], space[1], space[2]
    samples, n = path.shape
    link_cut[:] = 0.0
    pair_cut[:] = 0.0
    for t in (s - 1, s):
        if 0 <= t < samples - 1:
            for i in range(n):
                dq[i] = abs(path[t + 1, i] - path[t, i])
            _cutoffs(dq, 1.0, levers, link_levers, clearance, cutoff, adaptive, link_cut,
                     pair_cut)
    least[s] = distance_vector(path[s], model, table, link_cut, pair_cut, False, space[3],
                               values[s], clearance)
    done[s] = True


@numba.njit(cache=True)
def certify_paths(paths: np.ndarray, model: tuple, table: tuple, levers: np.ndarray,
                  link_levers: np.ndarray, clearance: float, cutoff: float, adaptive: bool,
                  max_depth: int, span: bool) -> np.ndarray:
    """
    Certify the segments of paths ``(m, steps + 1, n)``: ``(m, steps)`` bool.

    :param levers: ``(n, S + P)``: the sphere levers, then the self pairs'.
    :param link_levers: ``(n, L)``: per link the largest lever of its spheres.
    :param cutoff: where coarse distances stand (m), unless ``adaptive`` (module docstring).
    :param span: certify from both ends up to the first refusal only (module docstring).
    """
    m, samples, n = paths.shape
    pairs = model[14].shape[0]
    size = model[5].shape[0] + pairs
    out = np.zeros((m, samples - 1), dtype=np.bool_)
    space = (np.empty(link_levers.shape[1]), np.empty(pairs), np.empty(n), scratch(model, n))
    depth = max_depth + 2
    work = (np.empty((depth, n)), np.empty((depth, size)), np.empty((depth, size), np.int64),
            np.zeros(depth, np.int64), np.zeros(depth, np.int64), np.empty(n), np.empty(size),
            np.empty(n), np.empty(size))
    values = np.empty((samples, size))
    least = np.empty(samples)
    done = np.zeros(samples, dtype=np.bool_)
    for p in range(m):
        finite = True
        for s in range(samples):
            for i in range(n):
                if not math.isfinite(paths[p, s, i]):
                    finite = False
        if not finite:
            continue
        done[:] = False
        refused = -1
        for s in range(samples - 1):
            for t in (s, s + 1):
                _sample(paths[p], t, model, table, levers, link_levers, clearance, cutoff,
                        adaptive, space, values, least, done)
            if least[s] >= clearance and least[s + 1] >= clearance:
                out[p, s] = _segment(paths[p, s], paths[p, s + 1], values[s], values[s + 1],
                                     model, table, levers, link_levers, clearance, cutoff,
                                     adaptive, max_depth, space, work)
            if span and not out[p, s]:
                refused = s
                break
        if refused < 0:
            continue
        for s in range(samples - 2, refused, -1):
            for t in (s + 1, s):
                _sample(paths[p], t, model, table, levers, link_levers, clearance, cutoff,
                        adaptive, space, values, least, done)
            if least[s] < clearance or least[s + 1] < clearance or not _segment(
                    paths[p, s], paths[p, s + 1], values[s], values[s + 1], model, table,
                    levers, link_levers, clearance, cutoff, adaptive, max_depth, space, work):
                break
            out[p, s] = True
    return out


@numba.njit(cache=True)
def distances_many(q: np.ndarray, model: tuple, table: tuple, cutoff: float) -> np.ndarray:
    """Compute the distance vectors ``(m, S + P)`` of configurations ``(m, n)``."""
    m, n = q.shape
    out = np.empty((m, model[5].shape[0] + model[14].shape[0]))
    space = scratch(model, n)
    link_cut, pair_cut = np.full(model[13].shape[0], cutoff), np.full(model[14].shape[0], cutoff)
    for j in range(m):
        distance_vector(q[j], model, table, link_cut, pair_cut, False, space, out[j])
    return out


@numba.njit(cache=True)
def clearance_many(q: np.ndarray, model: tuple, table: tuple, cutoff: float) -> np.ndarray:
    """Compute the least entry of each configuration's distance vector, ``(m,)`` (pruned)."""
    m, n = q.shape
    out = np.empty(m)
    space = scratch(model, n)
    values = np.empty(model[5].shape[0] + model[14].shape[0])
    link_cut, pair_cut = np.full(model[13].shape[0], cutoff), np.full(model[14].shape[0], cutoff)
    for j in range(m):
        out[j] = distance_vector(q[j], model, table, link_cut, pair_cut, True, space, values)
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
    certify_paths(q[None], model, table, np.ones((1, 1)), np.ones((1, 1)), 0.0, np.inf, True, 4,
                  True)
