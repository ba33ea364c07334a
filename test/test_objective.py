"""The objective T = mu T1 + (1 - mu) T2 (eq. 6, 7), tested as the planner calls it."""

import numpy as np
from numpy.testing import assert_allclose
import pytest
from trajga_ros.core.objective import joint_motion_cost_axis_first, joint_weights
from trajga_ros.core.validate import FieldError


def test_cost_by_hand():
    # Joint 1 goes 0 -> 1 -> 0.5 (1.5 rad in all), joint 2 goes 0 -> -2 (2 rad).
    q = np.array([[0.0, 1.0, 0.5], [0.0, -1.0, -2.0]])            # joint axis first
    assert joint_motion_cost_axis_first(q, joint_weights(0.25)) == pytest.approx(
        0.25 * 1.5 + 0.75 * 2.0)


def test_cost_of_a_population():
    rng = np.random.default_rng(0)
    q = rng.uniform(-1.0, 1.0, (2, 5, 11))
    weights = joint_weights(0.5)
    costs = joint_motion_cost_axis_first(q, weights)
    assert costs.shape == (5,)
    for i in range(5):
        assert_allclose(costs[i], joint_motion_cost_axis_first(q[:, i], weights))
    assert joint_motion_cost_axis_first(q[..., :1], weights).tolist() == [0.0] * 5


def test_the_joint_axis_must_come_first():
    with pytest.raises(ValueError, match='joint axis first'):
        joint_motion_cost_axis_first(np.zeros((7, 2)), joint_weights(0.5))


@pytest.mark.parametrize('mu', [-0.5, 1.5, np.nan, True, '0.5'])
def test_mu_is_between_0_and_1(mu):
    with pytest.raises(FieldError, match=r'^mu must be a number in \[0, 1\], got '):
        joint_weights(mu)


@pytest.mark.parametrize('mu, weights', [(0.0, [0.0, 1.0]), (1.0, [1.0, 0.0])])
def test_mu_may_be_0_or_1(mu, weights):
    """The objective is defined at the ends: only one joint's motion counts."""
    assert_allclose(joint_weights(mu), weights)
    q = np.array([[0.0, 1.0, 3.0], [0.0, -2.0, -2.0]])
    assert joint_motion_cost_axis_first(q, joint_weights(mu)) == pytest.approx(
        3.0 if mu == 1.0 else 2.0)


def test_mu_is_for_two_joints_and_n_joints_take_a_weight_each():
    assert_allclose(joint_weights(0.3), [0.3, 0.7])
    with pytest.raises(FieldError, match='give 3 weights'):
        joint_weights(0.5, dof=3)
    assert_allclose(joint_weights([1.0, 0.0, 2.0], 3), [1.0, 0.0, 2.0])
    for bad in ([1.0, 1.0], [0.0, 0.0, 0.0], [1.0, -1.0, 1.0]):
        with pytest.raises(FieldError, match='weights'):
            joint_weights(bad, 3)


def test_the_cost_of_seven_joints_is_the_weighted_motion():
    rng = np.random.default_rng(7)
    q = rng.uniform(-3.0, 3.0, (7, 4, 11))
    weights = joint_weights(rng.uniform(0.0, 2.0, 7), 7)
    expected = np.einsum('j,jb->b', weights, np.abs(np.diff(q, axis=-1)).sum(axis=-1))
    assert_allclose(joint_motion_cost_axis_first(q, weights), expected)
