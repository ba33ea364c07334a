"""The parametric Hermite path (eq. 2, 8, 9) and its tangent rule."""

import numpy as np
from numpy.testing import assert_allclose
import pytest
from trajga_ros.core.hermite import (
    hermite_basis,
    knot_tangents,
    sample_curve,
    sample_path,
    sampling_matrix,
    to_polar,
)


def test_cardinal_functions_end_conditions():
    """Eq. 3: phi_i(x_j) = delta_ij, phi' = 0 at the knots; psi = 0 there, psi' = delta_ij."""
    h00, h10, h01, h11 = hermite_basis(np.array([0.0, 1.0]))
    assert_allclose(h00, [1, 0])
    assert_allclose(h01, [0, 1])
    assert_allclose(h10, [0, 0])
    assert_allclose(h11, [0, 0])
    e = 1e-6
    ahead = np.array(hermite_basis(np.array([e, 1.0])))
    behind = np.array(hermite_basis(np.array([0.0, 1.0 - e])))
    d = (ahead - behind) / e
    assert_allclose(d[0], [0, 0], atol=1e-5)
    assert_allclose(d[1], [1, 0], atol=1e-5)
    assert_allclose(d[2], [0, 0], atol=1e-5)
    assert_allclose(d[3], [0, 1], atol=1e-5)


def test_tangent_rule_by_hand():
    knots = np.array([[0.0, 0.0], [1.0, 1.0], [3.0, 1.0], [4.0, 0.0]])
    assert_allclose(knot_tangents(knots), [[1, 1], [1.5, 0.5], [1.5, -0.5], [1, -1]])


@pytest.mark.parametrize('space', ['cartesian', 'polar'])
def test_path_passes_through_every_knot(space):
    rng = np.random.default_rng(3)
    knots = rng.uniform(0.5, 1.5, (7, 5, 2))            # a batch of 7 paths with 5 knots
    samples = sample_path(knots, steps=4 * 10, space=space)
    assert samples.shape == (7, 41, 2)
    assert_allclose(samples[:, ::10], knots, atol=1e-12)


def test_path_has_the_chosen_tangents_at_the_knots():
    rng = np.random.default_rng(4)
    knots = rng.uniform(-1, 1, (2, 6))                   # axis first: (x, y) x 6 knots
    segments, per_segment = 5, 1000
    samples = sample_curve(knots, segments * per_segment)
    dt = 1.0 / per_segment
    derivative = np.gradient(samples, dt, axis=-1, edge_order=2)
    tangents = knot_tangents(knots.T).T
    assert_allclose(derivative[:, ::per_segment], tangents, atol=1e-3)


def test_sampling_matrix_is_an_affine_combination():
    matrix = sampling_matrix(4, 30)
    assert matrix.shape == (31, 4)
    assert_allclose(matrix.sum(axis=1), 1.0)
    assert_allclose(matrix[0], [1, 0, 0, 0])
    assert_allclose(matrix[-1], [0, 0, 0, 1])


def test_a_straight_line_stays_straight_and_even():
    knots = np.array([[0.0, 0.0], [1.0, 2.0], [2.0, 4.0]])
    samples = sample_path(knots, 8)
    assert_allclose(samples, np.linspace([0, 0], [2, 4], 9), atol=1e-12)


def test_polar_path_between_points_on_a_circle_is_an_arc():
    angles = np.radians([10.0, 60.0, 150.0])
    knots = 1.5 * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    samples = sample_path(knots, 40, space='polar', reference_radius=1.0)
    assert_allclose(np.hypot(*samples.T), 1.5, atol=1e-12)
    assert np.all(np.diff(np.arctan2(samples[:, 1], samples[:, 0])) > 0)


def test_polar_coordinates_unwrap_across_pi():
    points = np.array([[[-1.0, 0.1], [-1.0, -0.1]]]).transpose(2, 0, 1)
    angle = to_polar(points, 1.0)[0, 0]
    assert angle[1] - angle[0] == pytest.approx(np.radians(11.42), abs=0.01)


def test_bad_arguments():
    with pytest.raises(ValueError):
        sample_path(np.zeros((3, 2)), 0)
    with pytest.raises(ValueError):
        sample_path(np.zeros((3, 2)), 5, space='spherical')
