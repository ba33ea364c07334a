"""Time parameterisation: at rest at both ends, within the joint limits, through the path."""

import logging

import numpy as np
from numpy.testing import assert_allclose
import pytest
from support.kernels import COMPILED
from trajga_ros import fast
from trajga_ros.control.playback import interpolate
from trajga_ros.core.timing import per_joint_limits, time_parameterise
from trajga_ros.core.validate import FieldError
from trajga_ros.io.paths import config_path
from trajga_ros.io.scenario import load_scenario
from trajga_ros.planning import plan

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


def toppra_duration(q_path, vmax, amax):
    """Time the path with TOPP-RA on the same spline and grid: the oracle (the former code)."""
    pytest.importorskip('toppra')
    import toppra
    import toppra.algorithm
    import toppra.constraint
    logging.getLogger('toppra').setLevel(logging.WARNING)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q_path, axis=0), axis=1))])
    path = toppra.SplineInterpolator(s, q_path, bc_type='natural')
    vmax, amax = np.broadcast_to(vmax, (2,)), np.broadcast_to(amax, (2,))
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.stack([-vmax, vmax], axis=1)),
        toppra.constraint.JointAccelerationConstraint(np.stack([-amax, amax], axis=1))]
    instance = toppra.algorithm.TOPPRA(constraints, path, gridpoints=s,
                                       parametrizer='ParametrizeConstAccel')
    sd = np.maximum(instance.compute_parameterization(0.0, 0.0)[1], 0.0)
    return float(np.sum(2.0 * np.diff(s) / np.maximum(sd[:-1] + sd[1:], 1e-12)))


@pytest.fixture(scope='module')
def paper_paths():
    """Plan two of the paper's cases: their dense joint paths, and a smooth path."""
    paths = []
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(fast.DISABLE_VARIABLE, '1')  # the reference planner: any path will do
        for name in ('paper_one_obstacle_neg', 'paper_four_obstacles'):
            scenario = load_scenario(config_path(f'scenarios/{name}.yaml'))
            result = plan(scenario.problem, scenario.ga_config('default', seed=3))
            assert result.trajectory is not None
            paths.append(result.joint_path)
    return paths + [_smooth_path(200)]


LIMITS = [(1.0, 2.0), (VMAX, AMAX), (3.0, 0.7)]


@pytest.mark.parametrize('vmax, amax', LIMITS)
def test_duration_is_toppras_within_a_few_percent(paper_paths, vmax, amax):
    for path in paper_paths:
        trajectory = time_parameterise(path, vmax, amax)
        optimum = toppra_duration(path, vmax, amax)
        # Never faster than the optimum of the same problem; slower only where the
        # controller's quintic needs it.
        assert optimum * (1 - 1e-3) <= trajectory.duration <= optimum * 1.03
        assert np.array_equal(trajectory.q, path)


def _interpolated(trajectory, accelerations=True, samples=20):
    """Velocities and accelerations the controller (the fake arm's interpolation) commands."""
    qd, qdd = [], []
    for i in range(len(trajectory.t) - 1):
        t0, t1 = trajectory.t[i], trajectory.t[i + 1]
        extra = {'qdd0': trajectory.qdd[i], 'qdd1': trajectory.qdd[i + 1]} \
            if accelerations else {}
        for t in np.linspace(t0, t1, samples):
            state = interpolate(t0, trajectory.q[i], t1, trajectory.q[i + 1], t,
                                qd0=trajectory.qd[i], qd1=trajectory.qd[i + 1], **extra)
            qd.append(state.qd)
            qdd.append(state.qdd)
    return np.array(qd), np.array(qdd)


@pytest.mark.parametrize('vmax, amax', LIMITS)
@pytest.mark.parametrize('accelerations', [True, False], ids=['quintic', 'cubic'])
def test_the_controllers_interpolation_keeps_the_limits(paper_paths, vmax, amax,
                                                         accelerations):
    vmax, amax = np.broadcast_to(vmax, (2,)), np.broadcast_to(amax, (2,))
    for path in paper_paths:
        trajectory = time_parameterise(path, vmax, amax)
        assert np.all(np.abs(trajectory.qd) <= vmax * (1 + 1e-9))
        assert np.all(np.abs(trajectory.qdd) <= amax * (1 + 1e-9))
        qd, qdd = _interpolated(trajectory, accelerations)
        assert np.all(np.abs(qd) <= vmax * 1.01)
        assert np.all(np.abs(qdd) <= amax * 1.01)


def _random_paths(rng, count):
    """Polylines with corners, wavy curves and random walks, of 3 to 300 waypoints."""
    for k in range(count):
        if k % 3 == 0:
            corners = rng.uniform(0.0, 3.0, size=(rng.integers(2, 6), 2))
            yield np.concatenate([np.linspace(a, b, 20, endpoint=False)
                                  for a, b in zip(corners[:-1], corners[1:])] + [corners[-1:]])
        elif k % 3 == 1:
            s = np.linspace(0.0, 1.0, rng.integers(5, 300))
            yield np.stack([1.0 + rng.uniform(-2, 2) * s,
                            1.0 + rng.uniform(-1, 1) * np.sin(rng.uniform(1, 9) * s)], axis=1)
        else:
            yield np.cumsum(rng.normal(scale=0.05, size=(rng.integers(3, 100), 2)), axis=0)


@COMPILED
def test_compiled_and_reference_agree(paper_paths):
    rng = np.random.default_rng(0)
    for path in [*paper_paths, *_random_paths(rng, 30)]:
        vmax, amax = rng.uniform(0.2, 3.0, 2), rng.uniform(0.2, 5.0, 2)
        compiled = time_parameterise(path, vmax, amax, compiled=True)
        reference = time_parameterise(path, vmax, amax, compiled=False)
        # The same arithmetic in another order: rounding differences only (sd = sqrt(x) turns
        # a rounding of x = 1e-18 at a corner where the arm stops into 1e-9 rad/s).
        for name in ('t', 'q', 'qd', 'qdd'):
            assert_allclose(getattr(compiled, name), getattr(reference, name), rtol=1e-7,
                            atol=1e-6)


def test_random_paths_keep_the_limits_at_every_point():
    rng = np.random.default_rng(1)
    for path in _random_paths(rng, 30):
        vmax, amax = rng.uniform(0.2, 3.0, 2), rng.uniform(0.2, 5.0, 2)
        trajectory = time_parameterise(path, vmax, amax)
        assert np.all(np.isfinite(trajectory.t)) and np.all(np.diff(trajectory.t) > 0)
        assert np.all(np.abs(trajectory.qd) <= vmax * (1 + 1e-9))
        assert np.all(np.abs(trajectory.qdd) <= amax * (1 + 1e-9))
        assert_allclose(trajectory.qd[[0, -1]], 0.0)
        # The controller's quintic: within a few percent even on coarse paths with corners.
        _, qdd = _interpolated(trajectory, samples=10)
        assert np.all(np.abs(qdd) <= amax * 1.05)


def test_two_waypoints_are_a_straight_motion_at_rest_at_both_ends():
    trajectory = time_parameterise([[0.0, 0.0], [1.0, 0.5]], [1.0, 1.0], [2.0, 2.0])
    assert trajectory.duration > 1.0  # 1 rad at 1 rad/s from rest
    assert_allclose(trajectory.q[[0, -1]], [[0.0, 0.0], [1.0, 0.5]])
    assert_allclose(trajectory.q[:, 1], 0.5 * trajectory.q[:, 0], atol=1e-12)  # on the segment
    assert_allclose(trajectory.qd[[0, -1]], 0.0)
    assert np.all(np.diff(trajectory.t) > 0)
    assert np.all(np.abs(trajectory.qdd) <= 2.0 * (1 + 1e-9))


@COMPILED
@pytest.mark.parametrize('dof', [1, 3, 6, 7])
def test_any_number_of_joints_keeps_the_limits_compiled_as_the_reference(dof):
    rng = np.random.default_rng(dof)
    for _ in range(5):
        # Smooth joint paths, as a planner's are: each joint a sine arc, sampled unevenly.
        s = np.sort(np.concatenate([[0.0, 1.0], rng.uniform(0.0, 1.0, rng.integers(0, 60))]))
        amplitude, frequency = rng.uniform(-2.0, 2.0, dof), rng.uniform(0.2, 2.0, dof)
        path = amplitude * np.sin(frequency * np.pi * s[:, None]) + rng.uniform(-1, 1, dof)
        vmax, amax = rng.uniform(0.2, 3.0, dof), rng.uniform(0.2, 5.0, dof)
        compiled = time_parameterise(path, vmax, amax, compiled=True)
        reference = time_parameterise(path, vmax, amax, compiled=False)
        assert compiled.q.shape[1] == dof
        for name in ('t', 'q', 'qd', 'qdd'):
            assert_allclose(getattr(compiled, name), getattr(reference, name), rtol=1e-7,
                            atol=1e-6)
        assert np.all(np.abs(reference.qd) <= vmax * (1 + 1e-9))
        assert np.all(np.abs(reference.qdd) <= amax * (1 + 1e-9))
