"""Forward and inverse kinematics of the two-link arm, against hand computations."""

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
from numpy.testing import assert_allclose
import pytest
from trajga_ros.core.validate import FieldError
from trajga_ros.robot.two_link.kinematics import TwoLinkArm, wrap_into

FULL = np.array([[-np.pi, np.pi], [-np.pi, np.pi]])


def test_forward_by_hand():
    arm = TwoLinkArm(link_lengths=np.array([1.0, 0.5]))
    assert_allclose(arm.forward([0.0, 0.0]), [1.5, 0.0], atol=1e-12)
    assert_allclose(arm.forward([np.pi / 2, 0.0]), [0.0, 1.5], atol=1e-12)
    assert_allclose(arm.forward([0.0, np.pi / 2]), [1.0, 0.5], atol=1e-12)
    points = arm.joint_positions([0.0, np.pi / 2])
    assert_allclose(points, [[0, 0], [1, 0], [1, 0.5]], atol=1e-12)


def test_paper_start_and_target_in_joint_space():
    """PAPER_NOTES.md: the start is about (5.2, 40.1) deg, the target (148.6, 50.2) deg."""
    arm = TwoLinkArm()
    assert_allclose(np.degrees(arm.inverse([1.7, 0.8])), [5.2, 40.1], atol=0.05)
    assert_allclose(np.degrees(arm.inverse([-1.8, 0.2])), [148.6, 50.2], atol=0.05)


@pytest.mark.parametrize('elbow', ['down', 'up'])
@settings(max_examples=50, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_round_trip_over_random_reachable_points(elbow, seed):
    rng = np.random.default_rng(seed)
    arm = TwoLinkArm(link_lengths=rng.uniform(0.3, 1.5, 2), joint_limits=FULL, elbow=elbow)
    radius = rng.uniform(arm.inner_radius + 1e-6, arm.outer_radius - 1e-6, 200)
    angle = rng.uniform(-np.pi, np.pi, 200)
    xy = np.stack([radius * np.cos(angle), radius * np.sin(angle)], axis=1)
    q = arm.inverse(xy)
    assert_allclose(arm.forward(q), xy, atol=1e-9)
    assert np.all(q[:, 1] >= 0) if elbow == 'down' else np.all(q[:, 1] <= 0)
    # And joint -> Cartesian -> joint on the configured branch.
    assert_allclose(arm.inverse(arm.forward(q)), q, atol=1e-7)


def test_inverse_is_vectorised_over_any_leading_shape():
    arm = TwoLinkArm()
    xy = np.full((3, 4, 5, 2), [1.7, 0.8])
    assert arm.inverse(xy).shape == (3, 4, 5, 2)
    assert arm.within_limits(arm.inverse(xy)).shape == (3, 4, 5)


def test_unreachable_points_are_nan_and_outside_limits():
    arm = TwoLinkArm(link_lengths=np.array([1.0, 0.5]))
    q = arm.inverse([[2.0, 0.0], [0.2, 0.0], [1.5, 0.0], [0.5, 0.0]])
    assert np.isnan(q[:2]).all()
    assert np.isfinite(q[2:]).all()       # stretched and folded arm, exactly on the annulus
    assert not arm.reachable([2.0, 0.0])
    assert not arm.within_limits([np.nan, 0.0])


def test_joint_limits_decide_reachability():
    arm = TwoLinkArm()                    # both joints in [0, pi]
    assert arm.reachable([1.7, 0.8])
    assert not arm.reachable([1.7, -0.8])  # needs theta1 < 0


@pytest.mark.parametrize('limits, angle, expected', [
    ((0.0, np.pi), -0.5, -0.5),                       # outside, kept near the window
    ((0.0, 2 * np.pi), -0.5, 2 * np.pi - 0.5),        # shifted inside
    ((-np.pi / 2, 1.5 * np.pi), -2.5, 2 * np.pi - 2.5),  # shifted inside from below
    ((-np.pi / 2, np.pi), 3.5, 3.5),                  # no shift fits: the nearer one
])
def test_wrap_into(limits, angle, expected):
    assert_allclose(wrap_into(angle, limits), expected)


def test_workspace_bounds_contain_the_reachable_set():
    arm = TwoLinkArm()
    bounds = arm.workspace_bounds()
    rng = np.random.default_rng(0)
    q = rng.uniform(arm.joint_limits[:, 0], arm.joint_limits[:, 1], (5000, 2))
    xy = arm.forward(q)
    assert np.all(xy >= bounds[:, 0]) and np.all(xy <= bounds[:, 1])
    assert_allclose(bounds, [[-2, 2], [-1, 2]], atol=0.1)


@pytest.mark.parametrize(('kwargs', 'text'), [
    ({'link_lengths': np.array([1.0, 0.0])}, 'link_lengths[1] must be a finite number > 0'),
    ({'link_lengths': np.array([1.0, np.nan])}, 'link_lengths[1] must be a finite number > 0'),
    ({'link_lengths': [1.0]}, 'link_lengths must be a list of 2 finite numbers > 0'),
    ({'joint_limits': np.array([[1.0, 0.0], [0.0, 1.0]])}, 'joint_limits[0] must have lower'),
    ({'joint_limits': [[0.0, 1.0]]}, 'joint_limits must be a [lower, upper] pair (rad) for each'),
    ({'elbow': 'sideways'}, "elbow must be one of 'down', 'up', got 'sideways'"),
])
def test_bad_arms_are_refused(kwargs, text):
    with pytest.raises(FieldError) as caught:
        TwoLinkArm(**kwargs)
    assert str(caught.value).startswith(text)


def test_arm_values_are_normalised():
    arm = TwoLinkArm([1, 2], [[0, 3], [-1, 1]])
    assert arm.link_lengths.dtype == np.float64 and arm.joint_limits.shape == (2, 2)


# --- limits with a tolerance, the representative inside them (issue 12) ----------------------

@pytest.mark.parametrize('q', [(np.pi, np.radians(60.0)), (0.0, np.radians(60.0)),
                               (np.pi, 0.0), (np.pi, np.pi / 2)])
def test_a_pose_on_a_limit_is_solved_inside_the_limits(q):
    """theta1 = pi, not -pi; 0, not -1.7e-16; nothing within rounding is refused."""
    arm = TwoLinkArm()                                   # both joints in [0, pi]
    solved = arm.inverse(arm.forward(np.array(q)))
    assert arm.within_limits(solved)
    assert np.all(solved >= 0.0) and np.all(solved <= np.pi)
    assert_allclose(solved, q, atol=1e-6)
    assert not np.signbit(solved).any()                  # -0.0 is 0


def test_limits_have_a_tolerance_of_rounding_only():
    arm = TwoLinkArm()
    assert arm.within_limits([-1e-12, np.pi + 1e-12])
    assert not arm.within_limits([-1e-6, 0.5])
    assert wrap_into(-1e-12, (0.0, np.pi)) == 0.0
    assert wrap_into(-np.pi, (0.0, np.pi)) == np.pi


def test_representatives_list_every_turn_inside_the_limits():
    wide = TwoLinkArm(joint_limits=np.radians([[-200.0, 200.0], [0.0, 180.0]]))
    q = wide.inverse(wide.forward(np.radians([168.5, 30.0])))
    assert_allclose(np.degrees(wide.representatives(q)), [[-191.5, 30.0], [168.5, 30.0]])
    assert_allclose(wide.forward(wide.representatives(q)), wide.forward(q[None]).repeat(2, 0))
    narrow = TwoLinkArm()
    assert_allclose(narrow.representatives([-np.pi, 0.2]), [[np.pi, 0.2]])
    assert narrow.representatives([-0.5, 0.2]).shape == (0, 2)      # no turn fits
    assert narrow.representatives([0.5, -0.2]).shape == (0, 2)      # joint 2 outside
