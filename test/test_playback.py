"""Tests of trajga_ros.control.playback: joint_trajectory_controller's interpolation rules."""

from __future__ import annotations

import numpy as np
from numpy.testing import assert_allclose
import pytest
from trajga_ros.control.playback import interpolate, JointSample, Playback
from trajga_ros.core.timing import time_parameterise, Trajectory

Q0, Q1 = np.array([0.0, 1.0]), np.array([1.0, -1.0])
V0, V1 = np.array([0.5, 0.0]), np.array([-0.5, 1.0])
A0, A1 = np.array([1.0, 0.0]), np.array([0.0, -2.0])


def test_linear_without_velocities() -> None:
    sample = interpolate(1.0, Q0, 3.0, Q1, 1.5)
    assert_allclose(sample.q, Q0 + 0.25 * (Q1 - Q0))
    assert_allclose(sample.qd, (Q1 - Q0) / 2.0)
    assert_allclose(sample.qdd, 0.0)


@pytest.mark.parametrize('accelerations', [False, True], ids=['cubic', 'quintic'])
def test_polynomial_meets_both_ends(accelerations: bool) -> None:
    extra = {'qdd0': A0, 'qdd1': A1} if accelerations else {}
    start = interpolate(1.0, Q0, 3.0, Q1, 1.0, qd0=V0, qd1=V1, **extra)
    end = interpolate(1.0, Q0, 3.0, Q1, 3.0, qd0=V0, qd1=V1, **extra)
    assert_allclose(start.q, Q0, atol=1e-12)
    assert_allclose(start.qd, V0, atol=1e-12)
    assert_allclose(end.q, Q1, atol=1e-12)
    assert_allclose(end.qd, V1, atol=1e-12)
    if accelerations:
        assert_allclose(start.qdd, A0, atol=1e-12)
        assert_allclose(end.qdd, A1, atol=1e-12)


@pytest.mark.parametrize('accelerations', [False, True], ids=['cubic', 'quintic'])
def test_velocity_is_the_derivative_of_position(accelerations: bool) -> None:
    extra = {'qdd0': A0, 'qdd1': A1} if accelerations else {}
    h = 1e-6
    for t in (1.3, 2.0, 2.7):
        before = interpolate(1.0, Q0, 3.0, Q1, t - h, qd0=V0, qd1=V1, **extra)
        sample = interpolate(1.0, Q0, 3.0, Q1, t, qd0=V0, qd1=V1, **extra)
        after = interpolate(1.0, Q0, 3.0, Q1, t + h, qd0=V0, qd1=V1, **extra)
        assert_allclose(sample.qd, (after.q - before.q) / (2 * h), atol=1e-6)
        assert_allclose(sample.qdd, (after.qd - before.qd) / (2 * h), atol=1e-5)


def test_outside_the_segment_is_clamped_and_linear() -> None:
    late = interpolate(0.0, Q0, 1.0, Q1, 5.0, qd0=V0, qd1=V1)
    assert_allclose(late.q, Q1)
    assert_allclose(late.qd, Q1 - Q0)


def test_playback_from_the_arrival_state_then_hold() -> None:
    trajectory = Trajectory(np.array([1.0, 2.0]), np.array([Q0, Q1]),
                                       np.array([V0, np.zeros(2)]))
    before = JointSample.at_rest(np.array([0.1, 1.1]))
    playback = Playback(trajectory, before, 0.0)
    sample, finished = playback.sample(0.0)
    assert_allclose(sample.q, before.q)
    assert not finished
    sample, _ = playback.sample(1.0)
    assert_allclose(sample.q, Q0)
    assert_allclose(sample.qd, V0)
    sample, finished = playback.sample(2.5)
    assert finished
    assert_allclose(sample.q, Q1)
    assert_allclose(sample.qd, 0.0)
    assert playback.duration == 2.0


def test_playback_before_a_future_start_holds() -> None:
    trajectory = Trajectory(np.array([0.0, 1.0]), np.array([Q0, Q1]))
    playback = Playback(trajectory, JointSample.at_rest(Q0), before_time=-2.0)
    sample, finished = playback.sample(-3.0)
    assert_allclose(sample.q, Q0)
    assert not finished


def test_playback_reproduces_a_planned_trajectory_at_its_points() -> None:
    q = np.stack([np.linspace(0.1, 2.5, 20), np.linspace(0.7, 0.9, 20)], axis=1)
    timed = time_parameterise(q, 1.0, 2.0)
    trajectory = timed
    playback = Playback(trajectory, JointSample.at_rest(timed.q[0]))
    for t, q_expected, qd_expected in zip(timed.t[:-1], timed.q[:-1], timed.qd[:-1]):
        sample, _ = playback.sample(t)
        assert_allclose(sample.q, q_expected, atol=1e-12)
        assert_allclose(sample.qd, qd_expected, atol=1e-12)
    # Between the points the quintic keeps the velocity near the limit it was planned for.
    speeds = [np.abs(playback.sample(t)[0].qd).max() for t in np.linspace(0, timed.t[-1], 2000)]
    assert max(speeds) <= 1.0 * 1.02


def test_playback_needs_a_point() -> None:
    with pytest.raises(ValueError, match='at least one point'):
        Playback(Trajectory(np.zeros(0), np.zeros((0, 2))), JointSample.at_rest(Q0))
