"""
Fused, compiled scoring of whole populations of candidates (``PathModel.evaluate``).

For every candidate: the ordered knots, the Hermite samples, the inverse kinematics and the
limits (:mod:`trajga_ros.fast.paths`), the continuous check (:mod:`trajga_ros.fast.certify`) and
the objective ``T = mu T1 + (1 - mu) T2``, ``Tj = sum_i |theta_i^(j) - theta_(i-1)^(j)|``
(eq. 6, 7), in one pass without temporary arrays of the population's size. The violation counts
invalid samples plus uncertified steps, as the reference does; 0 means feasible.

The entry points release the GIL (``nogil``): they touch no Python object, and a node's other
threads (its executor) keep running while a plan computes.
"""

from __future__ import annotations

import numba
import numpy as np
from trajga_ros.fast import certify, paths
from trajga_ros.fast.paths import (
    CLEARANCE,
    L1,
    L2,
    MARGIN,
    SECOND_LOOK,
    SUBDIVISIONS,
    WEIGHT1,
    WEIGHT2,
)


@numba.njit(cache=True)
def trace(row: np.ndarray, weights: np.ndarray, end_weights: np.ndarray, fspec: np.ndarray,
          ispec: np.ndarray, kx: np.ndarray, ky: np.ndarray, first: np.ndarray,
          second: np.ndarray, q1: np.ndarray, q2: np.ndarray, valid: np.ndarray,
          trig: np.ndarray) -> tuple[float, float]:
    """
    Joint path (into ``q1``, ``q2``, ``valid``, ``trig``) and cost ``T`` (rad) of one candidate.

    :return: ``(cost, invalid samples)``; the cost is NaN when a sample is unreachable (and
        joint 1 is not unwrapped), as in the reference.
    """
    paths.ordered_knots(row, fspec, kx, ky)
    paths.sample(kx, ky, weights, end_weights, fspec, ispec, first, second)
    paths.joint_path(first, second, fspec, ispec, q1, q2, valid, trig)
    invalid = 0.0
    for j in range(valid.shape[0]):
        if not valid[j]:
            invalid += 1.0
    motion1 = 0.0
    motion2 = 0.0
    for i in range(q1.shape[0] - 1):
        motion1 += abs(q1[i + 1] - q1[i])
        motion2 += abs(q2[i + 1] - q2[i])
    return (0.0 + fspec[WEIGHT1] * motion1) + fspec[WEIGHT2] * motion2, invalid


@numba.njit(cache=True)
def unsafe(q1: np.ndarray, q2: np.ndarray, trig: np.ndarray, fspec: np.ndarray,
           ispec: np.ndarray, obstacles: np.ndarray, radii: np.ndarray, lengths: np.ndarray,
           safe: np.ndarray) -> float:
    """Uncertified intervals of a joint path (:func:`trace`'s), ``safe`` scratch."""
    certify.certify(q1, q2, trig, lengths, obstacles, radii, fspec[CLEARANCE], fspec[MARGIN],
                    ispec[SUBDIVISIONS], ispec[SECOND_LOOK] != 0, safe)
    count = 0.0
    for i in range(safe.shape[0]):
        if not safe[i]:
            count += 1.0
    return count


@numba.njit(cache=True)
def score(row: np.ndarray, weights: np.ndarray, end_weights: np.ndarray, fspec: np.ndarray,
          ispec: np.ndarray, obstacles: np.ndarray, radii: np.ndarray, lengths: np.ndarray,
          kx: np.ndarray, ky: np.ndarray, first: np.ndarray, second: np.ndarray,
          q1: np.ndarray, q2: np.ndarray, valid: np.ndarray, safe: np.ndarray,
          trig: np.ndarray) -> tuple[float, float]:
    """
    Cost ``T`` (rad) and violation of one candidate; the arrays after ``lengths`` are scratch.

    :param row: interior points (m), shape ``(2k,)``.
    :return: ``(cost, violation)``: :func:`trace`'s cost, invalid samples plus uncertified
        intervals (:func:`unsafe`).
    """
    cost, invalid = trace(row, weights, end_weights, fspec, ispec, kx, ky, first, second, q1,
                          q2, valid, trig)
    return cost, invalid + unsafe(q1, q2, trig, fspec, ispec, obstacles, radii, lengths, safe)


@numba.njit(cache=True, nogil=True)
def evaluate_population(values: np.ndarray, weights: np.ndarray, end_weights: np.ndarray,
                        fspec: np.ndarray, ispec: np.ndarray, obstacles: np.ndarray,
                        radii: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """
    Cost ``T`` (rad) and violation of every candidate (``PathModel.evaluate``).

    :param values: interior points (m), shape ``(n, 2k)``.
    :param weights: the sampling matrix, shape ``(steps + 1, k + 2)``.
    :param end_weights: the end tangents' weights, shape ``(2, steps + 1)``.
    :param obstacles: the obstacles near the arm (m), shape ``(o, 2)``; ``radii`` their
        distances from the base.
    :return: ``(cost, violation)``, each of shape ``(n,)``.
    """
    n, k = values.shape[0], values.shape[1] // 2
    samples = weights.shape[0]
    lengths = np.array([fspec[L1], fspec[L2]])
    kx, ky = np.empty(k + 2), np.empty(k + 2)
    first, second = np.empty(samples), np.empty(samples)
    q1, q2 = np.empty(samples), np.empty(samples)
    valid = np.empty(samples, dtype=np.bool_)
    safe = np.empty(samples - 1, dtype=np.bool_)
    trig = np.empty((4, samples))
    cost, violation = np.empty(n), np.empty(n)
    for c in range(n):
        cost[c], violation[c] = score(values[c], weights, end_weights, fspec, ispec, obstacles,
                                      radii, lengths, kx, ky, first, second, q1, q2, valid,
                                      safe, trig)
    return cost, violation


@numba.njit(cache=True, nogil=True)
def joint_paths(values: np.ndarray, weights: np.ndarray, end_weights: np.ndarray,
                fspec: np.ndarray, ispec: np.ndarray
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """
    Sample every candidate's path, its joint path and validity (``PathModel.joint_paths``).

    :return: ``(samples, q, valid)``, axis first: shapes ``(2, n, steps + 1)`` (``x, y`` or
        ``psi, rho``), ``(2, n, steps + 1)`` (rad) and ``(n, steps + 1)``.
    """
    n, k = values.shape[0], values.shape[1] // 2
    count = weights.shape[0]
    kx, ky = np.empty(k + 2), np.empty(k + 2)
    out = np.empty((2, n, count))
    q = np.empty((2, n, count))
    valid = np.empty((n, count), dtype=np.bool_)
    trig = np.empty((4, count))
    for c in range(n):
        paths.ordered_knots(values[c], fspec, kx, ky)
        paths.sample(kx, ky, weights, end_weights, fspec, ispec, out[0, c], out[1, c])
        paths.joint_path(out[0, c], out[1, c], fspec, ispec, q[0, c], q[1, c], valid[c],
                         trig)
    return out, q, valid


@numba.njit(cache=True, nogil=True)
def certify_paths(q: np.ndarray, lengths: np.ndarray, obstacles: np.ndarray,
                  radii: np.ndarray, clearance: float, margin: float, depth: int,
                  second_look: bool) -> np.ndarray:
    """
    Run the continuous check of joint paths ``q`` (rad), shape ``(2, n, steps + 1)``.

    :return: certified intervals, shape ``(n, steps)`` (``interval_safety_axis_first``).
    """
    n, count = q.shape[1], q.shape[2]
    safe = np.empty((n, count - 1), dtype=np.bool_)
    trig = np.empty((4, count))
    for c in range(n):
        q1, q2 = np.ascontiguousarray(q[0, c]), np.ascontiguousarray(q[1, c])
        certify.directions(q1, q2, trig)
        certify.certify(q1, q2, trig, lengths, obstacles, radii, clearance, margin, depth,
                        second_look, safe[c])
    return safe
