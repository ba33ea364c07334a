"""
Parametric piecewise cubic Hermite paths through the start, the interior points and the target.

Tian & Collins (2004) interpolate ``y = S(x)`` (eq. 2) with the cardinal functions of eq. 8 and
9. A function of ``x`` cannot move backward in ``x`` (the paper's own case 3 does), so each
coordinate is interpolated against a curve parameter instead: ``P(t) = (x(t), y(t))``, with the
same cubic Hermite cardinal functions on every segment, which makes the path C1 and pass through
every knot. Knot ``i`` sits at ``t = i`` (one unit of parameter per segment, so every segment
gets the same number of steps), and the tangent rule is finite differences (Catmull-Rom):

    m_i = (P_{i+1} - P_{i-1}) / 2  inside,   m_0 = P_1 - P_0,   m_n = P_n - P_{n-1}  at the ends,

so the path leaves the start toward the first interior point. With this rule a sampled path is
one fixed linear map of its knots (:func:`sampling_matrix`), which makes a whole population's
paths a single matrix product. The same cubic can be written in polar coordinates about the
arm's base instead (:data:`PATH_SPACES`, :func:`sample_path`). The samplers take the coordinate
axis first, ``(2, ..., knots)``, and batch over the axes between: the planner's hot path.
"""

from __future__ import annotations

import functools

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def hermite_basis(u: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """
    Evaluate the cubic Hermite cardinal functions on one segment at local coordinate ``u``.

    On ``x_i <= x < x_{i+1}`` with ``w = x_{i+1} - x_i`` and ``u = (x - x_i) / w``, eq. 8 and 9
    reduce to ``phi_i = 2u^3 - 3u^2 + 1``, ``phi_{i+1} = -2u^3 + 3u^2`` (values) and
    ``psi_i = w (u^3 - 2u^2 + u)``, ``psi_{i+1} = w (u^3 - u^2)`` (slopes): this returns the
    four polynomials without the factor ``w``.

    :param u: local coordinate in ``[0, 1]``, any shape.
    :return: ``(h00, h10, h01, h11)``: weights of ``P_i``, ``w m_i``, ``P_{i+1}``, ``w m_{i+1}``.
    """
    u = np.asarray(u, dtype=float)
    u2 = u * u
    u3 = u2 * u
    return 2 * u3 - 3 * u2 + 1, u3 - 2 * u2 + u, 3 * u2 - 2 * u3, u3 - u2


def to_polar(points: ArrayLike, reference_radius: float) -> FloatArray:
    """
    Polar coordinates of points as lengths: ``(rho_ref * psi, rho)``, coordinate axis first.

    The angle ``psi`` is unwrapped along the last (point) axis, so that consecutive points
    differ by at most pi; scaling it by ``reference_radius`` (m) makes both coordinates
    lengths, so that the tangent rule mixes them sensibly.

    :param points: positions (m), shape ``(2, ..., n)``.
    :return: ``(rho_ref * psi, rho)``, shape ``(2, ..., n)``.
    """
    x, y = np.asarray(points, dtype=float)
    angle = np.arctan2(y, x)
    if angle.shape[-1] > 1:
        # np.unwrap, without its generality: a turn added wherever a step exceeds pi.
        step = np.diff(angle, axis=-1)
        turns = np.cumsum(np.round(step / (2.0 * np.pi)), axis=-1)
        angle[..., 1:] -= 2.0 * np.pi * turns
    return np.stack([reference_radius * angle, np.sqrt(x * x + y * y)])


#: The coordinates the Hermite cubic is written in (see :func:`sample_path`).
PATH_SPACES = ('cartesian', 'polar')


@functools.lru_cache(maxsize=64)
def tangent_matrix(knot_count: int) -> FloatArray:
    """
    Build the matrix ``D`` with ``tangents = D @ knots`` (the finite-difference rule).

    :param knot_count: number of knots ``n + 1 >= 2``.
    :return: read-only array of shape ``(knot_count, knot_count)``.
    """
    if knot_count < 2:
        raise ValueError(f'a path needs at least 2 knots, got {knot_count}')
    last = knot_count - 1
    differences = np.zeros((knot_count, knot_count))
    inner = np.arange(1, last)
    differences[inner, inner + 1] = 0.5
    differences[inner, inner - 1] = -0.5
    differences[0, [0, 1]] = [-1.0, 1.0]
    differences[last, [last - 1, last]] = [-1.0, 1.0]
    differences.setflags(write=False)
    return differences


def knot_tangents(knots: ArrayLike) -> FloatArray:
    """
    Tangents ``dP/dt`` at the knots by the finite-difference rule.

    :param knots: knot positions, shape ``(..., n + 1, d)``.
    :return: tangents, same shape.
    """
    knots = np.asarray(knots, dtype=float)
    return tangent_matrix(knots.shape[-2]) @ knots


@functools.lru_cache(maxsize=64)
def end_tangent_weights(knot_count: int, steps: int) -> FloatArray:
    """
    Weights of the end tangents ``m_0`` and ``m_n`` in every sample (the ``h10``, ``h11`` terms).

    :return: read-only array of shape ``(2, steps + 1)``: row 0 for ``m_0`` (non-zero on the
        first segment only), row 1 for ``m_n`` (on the last segment).
    """
    segments = knot_count - 1
    t = np.linspace(0.0, float(segments), steps + 1)
    segment = np.minimum(np.floor(t).astype(int), segments - 1)
    _, h10, _, h11 = hermite_basis(t - segment)
    weights = np.stack([np.where(segment == 0, h10, 0.0),
                        np.where(segment == segments - 1, h11, 0.0)])
    weights.setflags(write=False)
    return weights


@functools.lru_cache(maxsize=64)
def sampling_matrix(knot_count: int, steps: int) -> FloatArray:
    """
    Build the matrix ``W`` with ``samples = W @ knots`` (the rule of the module docstring).

    Sample ``j`` sits at ``t_j = j (n) / steps`` for ``n = knot_count - 1`` segments; on segment
    ``i`` with ``u = t_j - i`` it is ``h00 P_i + h10 m_i + h01 P_{i+1} + h11 m_{i+1}`` (eq. 2
    with eq. 8, 9 on a unit-width segment), and the tangents are ``m = D @ P``.

    :param knot_count: number of knots ``n + 1 >= 2``.
    :param steps: number of steps ``m >= 1``.
    :return: read-only array of shape ``(steps + 1, knot_count)``; each row sums to 1.
    """
    segments = knot_count - 1
    t = np.linspace(0.0, float(segments), steps + 1)
    segment = np.minimum(np.floor(t).astype(int), segments - 1)
    h00, h10, h01, h11 = hermite_basis(t - segment)
    rows = np.arange(steps + 1)
    values = np.zeros((steps + 1, knot_count))
    slopes = np.zeros((steps + 1, knot_count))
    values[rows, segment] = h00
    values[rows, segment + 1] = h01
    slopes[rows, segment] = h10
    slopes[rows, segment + 1] = h11
    matrix = values + slopes @ tangent_matrix(knot_count)
    matrix.setflags(write=False)
    return matrix


def sample_path(knots: ArrayLike, steps: int, space: str = 'cartesian',
                reference_radius: float = 1.0,
                flat_ends: tuple[bool, bool] = (False, False)) -> FloatArray:
    """
    Sample the Hermite path through ``knots`` at ``steps + 1`` evenly spaced parameters.

    ``space = 'cartesian'`` interpolates ``(x(t), y(t))``, the paper's reading, and returns
    positions. ``'polar'`` interpolates the polar coordinates about the arm's base,
    ``(rho_ref psi(t), rho(t))``, and returns ``(psi, rho)``, which the inverse kinematics
    takes directly (:meth:`trajga_ros.robot.two_link.kinematics.TwoLinkArm.inverse_polar`);
    :func:`path_positions` turns them into positions. For an arm on a revolute base, arcs
    around the base, which keep the elbow still, are straight lines in polar coordinates, and
    the minimum-rotation paths of the paper's cases are close to such arcs. Both pass through
    every knot with C1 continuity in their space; the first and last samples are the end knots.
    The coordinate axis comes first, so that a whole population is one matrix product.

    :param knots: start, interior points and target (m), shape ``(2, ..., k + 2)``.
    :param steps: number of steps ``m >= 1`` along the path.
    :param space: ``'cartesian'`` or ``'polar'`` (:data:`PATH_SPACES`).
    :param reference_radius: for ``'polar'``, the radius (m) that turns angles into lengths.
    :param flat_ends: for the start and the target, whether the path leaves (reaches) it with
        no radial velocity about the base: the radial part of that end's tangent is removed.
        At the edge of the reachable annulus (the stretched or folded arm) this is the only way
        the joint path is not singular there: the elbow angle grows like the square root of
        the radial motion, so a path with radial velocity at the edge swings both joints
        infinitely fast (and joint 1 past a limit it starts on), where one tangent to the
        edge moves them linearly, as a straight joint motion from that pose does.
    :return: ``(x, y)`` (m) or ``(psi, rho)`` (rad, m), shape ``(2, ..., steps + 1)``.
    """
    if space not in PATH_SPACES:
        raise ValueError(f'space must be one of {PATH_SPACES}, got {space!r}')
    knots = np.asarray(knots, dtype=float)
    coordinates = knots if space == 'cartesian' else to_polar(knots, reference_radius)
    samples = sample_curve(coordinates, steps)
    if any(flat_ends):
        weights = end_tangent_weights(knots.shape[-1], steps)
        for end, (row, first, second) in enumerate(((0, 0, 1), (1, -2, -1))):
            if not flat_ends[end]:
                continue
            tangent = coordinates[..., second] - coordinates[..., first]
            if space == 'polar':
                samples[1] -= tangent[1][..., None] * weights[row]
            else:
                point = knots[..., second if end else first]
                unit = point / np.maximum(np.linalg.norm(point, axis=0), 1e-300)
                radial = np.sum(tangent * unit, axis=0)
                samples -= (radial * unit)[..., None] * weights[row]
    if space == 'polar':
        samples[0] /= reference_radius
    return samples


def path_positions(samples: ArrayLike, space: str) -> FloatArray:
    """
    Positions (m) of samples of :func:`sample_path`, shape ``(2, ...)``: ``(x, y)``.

    :param samples: ``(x, y)`` for ``'cartesian'`` (returned as they are), ``(psi, rho)`` for
        ``'polar'``.
    """
    if space == 'cartesian':
        return np.asarray(samples, dtype=float)
    psi, rho = np.asarray(samples, dtype=float)
    return np.stack([rho * np.cos(psi), rho * np.sin(psi)])


def sample_curve(knots: ArrayLike, steps: int) -> FloatArray:
    """
    Sample the Hermite cubic through knots in any coordinates, coordinate axis first.

    :param knots: knots, shape ``(d, ..., k + 2)``.
    :param steps: number of steps ``m >= 1``.
    :return: samples, shape ``(d, ..., steps + 1)``; the first and last are the end knots.
    """
    if steps < 1:
        raise ValueError(f'steps must be >= 1, got {steps}')
    knots = np.asarray(knots, dtype=float)
    points = knots @ sampling_matrix(knots.shape[-1], steps).T
    points[..., 0] = knots[..., 0]
    points[..., -1] = knots[..., -1]
    return points
