"""
The parametric Hermite path (eq. 2, 8, 9) and its tangent rule.

:func:`sample_path` is tested as the planner calls it: coordinate axis first, a population of
paths at once, returning ``(x, y)`` or ``(psi, rho)``.
"""

import numpy as np
from numpy.testing import assert_allclose
import pytest
from trajga_ros.core.hermite import (
    hermite_basis,
    knot_tangents,
    path_positions,
    PATH_SPACES,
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


@pytest.mark.parametrize('space', PATH_SPACES)
def test_path_passes_through_every_knot(space):
    rng = np.random.default_rng(3)
    knots = rng.uniform(0.5, 1.5, (2, 7, 5))            # (x, y) x 7 paths x 5 knots
    samples = sample_path(knots, steps=4 * 10, space=space)
    assert samples.shape == (2, 7, 41)
    assert_allclose(path_positions(samples, space)[..., ::10], knots, atol=1e-12)


def test_polar_samples_are_angle_and_radius():
    knots = np.array([[1.0, 0.0, -1.0], [0.0, 1.0, 0.0]])        # a half turn, radius 1
    psi, rho = sample_path(knots, 20, space='polar', reference_radius=1.0)
    assert_allclose(rho, 1.0, atol=1e-12)
    assert_allclose(psi, np.linspace(0.0, np.pi, 21), atol=1e-12)   # even along the arc


@pytest.mark.parametrize('space', PATH_SPACES)
def test_path_is_c1_in_its_space(space):
    """No corner at the interior knots: one-sided slopes agree (C1, eq. 3)."""
    rng = np.random.default_rng(5)
    knots = rng.uniform(0.5, 1.5, (2, 4))
    per_segment = 2000
    samples = sample_path(knots, 3 * per_segment, space=space)
    for knot in (per_segment, 2 * per_segment):
        before = samples[:, knot] - samples[:, knot - 1]
        after = samples[:, knot + 1] - samples[:, knot]
        assert_allclose(after, before, atol=1e-5)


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
    knots = np.array([[0.0, 1.0, 2.0], [0.0, 2.0, 4.0]])
    samples = sample_path(knots, 8)
    assert_allclose(samples, np.linspace([0, 0], [2, 4], 9).T, atol=1e-12)


def test_polar_path_between_points_on_a_circle_is_an_arc():
    angles = np.radians([10.0, 60.0, 150.0])
    knots = 1.5 * np.stack([np.cos(angles), np.sin(angles)])
    samples = sample_path(knots, 40, space='polar', reference_radius=1.0)
    xy = path_positions(samples, 'polar')
    assert_allclose(np.hypot(*xy), 1.5, atol=1e-12)
    assert np.all(np.diff(np.arctan2(xy[1], xy[0])) > 0)


def test_polar_coordinates_unwrap_across_pi():
    points = np.array([[[-1.0, 0.1], [-1.0, -0.1]]]).transpose(2, 0, 1)
    angle = to_polar(points, 1.0)[0, 0]
    assert angle[1] - angle[0] == pytest.approx(np.radians(11.42), abs=0.01)


def test_bad_arguments():
    with pytest.raises(ValueError):
        sample_path(np.zeros((2, 3)), 0)
    with pytest.raises(ValueError):
        sample_path(np.zeros((2, 3)), 5, space='spherical')


@pytest.mark.parametrize('space', PATH_SPACES)
def test_flat_ends_leave_and_reach_the_ends_with_no_radial_velocity(space):
    """From the stretched arm, radial velocity would swing the joints infinitely fast."""
    knots = np.array([[2.0, 1.0, -0.5, -1.9], [0.0, 0.8, 1.2, 0.3]])[:, None, :]
    plain = sample_path(knots, 6000, space, 1.5)
    flat = sample_path(knots, 6000, space, 1.5, flat_ends=(True, True))
    radius = np.hypot(*path_positions(flat, space)[:, 0])
    plain_radius = np.hypot(*path_positions(plain, space)[:, 0])
    step = 3.0 / 6000
    # The radial speed at each end: zero for the flat path, not for the plain one.
    for first, second in ((0, 1), (-1, -2)):
        assert abs(radius[second] - radius[first]) / step < 1e-2
        assert abs(plain_radius[second] - plain_radius[first]) / step > 0.1
    assert_allclose(path_positions(flat, space)[:, 0, [0, -1]], knots[:, 0, [0, -1]],
                    atol=1e-12)
    # Only the end segments change.
    middle = slice(2500, 3500)
    assert_allclose(flat[..., middle], plain[..., middle])
