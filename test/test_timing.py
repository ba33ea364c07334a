"""Time parameterisation: at rest at both ends, within the joint limits, through the path."""

import numpy as np
from numpy.testing import assert_allclose
import pytest
from trajga_ros.core.timing import per_joint_limits, time_parameterise
from trajga_ros.core.validate import FieldError

VMAX = np.array([1.0, 0.5])
AMAX = np.array([2.0, 1.0])


def _smooth_path(n=120):
    s = np.linspace(0.0, 1.0, n)
    return np.stack([0.1 + 2.5 * s, 0.7 + 0.4 * np.sin(3 * s)], axis=1)


def test_trajectory_starts_and_ends_at_rest_within_the_limits():
    path = _smooth_path()
    trajectory = time_parameterise(path, VMAX, AMAX)
    assert trajectory.t[0] == 0.0 and np.all(np.diff(trajectory.t) > 0)
    assert_allclose(trajectory.q, path, atol=1e-9)
    assert_allclose(trajectory.qd[[0, -1]], 0.0)
    assert np.all(np.abs(trajectory.qd) <= VMAX * (1 + 1e-3))
    assert np.all(np.abs(trajectory.qdd) <= AMAX * (1 + 1e-2))
    # Time-optimal: some joint is at one of its limits most of the way.
    speed = np.max(np.abs(trajectory.qd) / VMAX, axis=1)
    assert np.median(speed) > 0.9


def test_velocities_integrate_to_the_positions():
    trajectory = time_parameterise(_smooth_path(400), VMAX, AMAX)
    dt = np.diff(trajectory.t)[:, None]
    mean_velocity = 0.5 * (trajectory.qd[1:] + trajectory.qd[:-1])
    assert_allclose(np.cumsum(mean_velocity * dt, axis=0), trajectory.q[1:] - trajectory.q[0],
                    atol=5e-3)


def test_a_longer_path_takes_longer_and_a_faster_arm_less():
    path = _smooth_path()
    base = time_parameterise(path, VMAX, AMAX).duration
    assert time_parameterise(path * 2, VMAX, AMAX).duration > base
    assert time_parameterise(path, 2 * VMAX, 2 * AMAX).duration < base


def test_rest_to_rest_straight_line_duration_by_hand():
    """A 1 rad move at 1 rad/s and 2 rad/s^2: 0.5 s ramps and 0.5 s cruise, 1.5 s in all."""
    path = np.stack([np.linspace(0, 1, 201), np.zeros(201)], axis=1)
    trajectory = time_parameterise(path, [1.0, 1.0], [2.0, 2.0])
    assert trajectory.duration == pytest.approx(1.5, rel=0.02)


def test_single_point_and_repeated_points():
    trajectory = time_parameterise([[0.3, 0.4]], VMAX, AMAX)
    assert trajectory.duration == 0.0 and trajectory.q.shape == (1, 2)
    doubled = np.repeat(_smooth_path(30), 2, axis=0)
    trajectory = time_parameterise(doubled, VMAX, AMAX)
    assert np.all(np.diff(trajectory.t) > 0) and len(trajectory.t) == 30


@pytest.mark.parametrize('vmax, amax', [(0.0, 1.0), (1.0, -1.0), (np.nan, 1.0)])
def test_bad_limits_are_refused(vmax, amax):
    with pytest.raises(ValueError):
        time_parameterise(_smooth_path(), vmax, amax)


def test_non_finite_path_is_refused():
    path = _smooth_path()
    path[3, 1] = np.nan
    with pytest.raises(ValueError):
        time_parameterise(path, VMAX, AMAX)


def test_limits_for_all_joints_or_per_joint():
    assert_allclose(per_joint_limits(2.0, 2, 'max_velocity'), [2.0, 2.0])
    assert_allclose(per_joint_limits(np.array([2.0]), 2, 'max_velocity'), [2.0, 2.0])
    assert_allclose(per_joint_limits([0.5, 0.8], 2, 'max_velocity'), [0.5, 0.8])
    with pytest.raises(FieldError, match=r'^max_velocity\[1\] must be a finite number > 0'):
        per_joint_limits([0.5, 0.0], 2, 'max_velocity')
    with pytest.raises(FieldError, match='max_acceleration must be a finite number > 0 or a'):
        per_joint_limits([1.0, 1.0, 1.0], 2, 'max_acceleration')
