"""Time parameterisation of rough polylines: sharp corners, a corner before the last waypoint."""

import logging

import numpy as np
from numpy.testing import assert_allclose, assert_array_equal
import pytest
from support.kernels import COMPILED
from trajga_ros.core.timing import quintic_peak_acceleration, time_parameterise
from trajga_ros.core.topp import duration, LimitRows, spline_derivatives

# The 2-joint path whose last interval took 3e11 s: the forward pass stopped the arm at the
# last-but-one waypoint (a negative gain at the corner before it), and the last interval, at
# rest at both ends with a constant path acceleration, never ended.
CORNER_PATH = np.array([[0.025, 0.151], [0.196, 0.231], [0.351, 0.007], [0.089, 0.297],
                        [0.014, 0.427]])
CORNER_VMAX = np.array([0.41, 2.78])
CORNER_AMAX = np.array([0.67, 4.66])
# Measured on 120 seeded paths: duration / lower_bound up to 11; the controller's quintic
# within 4.5 % of the acceleration limits (the rounds stop after 12 on the coarsest paths).
LOWER_BOUND_FACTOR = 25.0
QUINTIC_TOLERANCE = 0.05


def rest_to_rest_time(distance, vmax, amax):
    """Shortest time (s) to move ``distance`` (rad) from rest to rest: bang-bang or trapezoid."""
    distance = np.abs(distance)
    return np.where(distance < vmax ** 2 / amax, 2.0 * np.sqrt(distance / amax),
                    distance / vmax + vmax / amax)


def lower_bound(q, vmax, amax):
    """
    Return a duration (s) no trajectory through ``q`` within the limits can beat.

    Between two waypoints some joint moves ``|dq|`` at ``vmax`` at most; and each joint goes
    from its first to its last angle from rest to rest.
    """
    along = np.sum(np.max(np.abs(np.diff(q, axis=0)) / vmax, axis=1))
    return max(along, float(np.max(rest_to_rest_time(q[-1] - q[0], vmax, amax))))


def rough_paths(rng, count):
    """Random walks and polylines with sharp corners, 2 to 7 joints, some near-zero steps."""
    for k in range(count):
        dof = int(rng.integers(2, 8))
        if k % 2:
            path = np.cumsum(rng.normal(scale=0.15, size=(rng.integers(3, 40), dof)), axis=0)
        else:
            corners = rng.uniform(-1.5, 1.5, size=(rng.integers(3, 7), dof))
            path = np.concatenate(
                [np.linspace(a, b, int(rng.integers(1, 6)), endpoint=False)
                 for a, b in zip(corners[:-1], corners[1:])] + [corners[-1:]])
        if k % 5 == 0:  # a waypoint a micro-radian from the one before it
            i = int(rng.integers(1, len(path)))
            path = np.insert(path, i, path[i - 1] + 1e-6 * rng.normal(size=dof), axis=0)
        yield path, rng.uniform(0.3, 3.0, dof), rng.uniform(0.5, 5.0, dof)


def plain_duration(q, vmax, amax):
    """Return the duration (s) of the two passes alone, before any round for the quintic."""
    ds = np.linalg.norm(np.diff(q, axis=0), axis=1)
    dq, ddq = spline_derivatives(q, ds)
    x = LimitRows(dq, ddq, ds, vmax, amax).fastest_progress(np.ones(len(ds)))
    return duration(x, ds.tolist())


def toppra_duration(q, vmax, amax):
    """TOPP-RA on the same spline and grid, any number of joints (s); None when it fails."""
    pytest.importorskip('toppra')
    import toppra
    import toppra.algorithm
    import toppra.constraint
    logging.getLogger('toppra').setLevel(logging.ERROR)
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
    constraints = [
        toppra.constraint.JointVelocityConstraint(np.stack([-vmax, vmax], axis=1)),
        toppra.constraint.JointAccelerationConstraint(np.stack([-amax, amax], axis=1))]
    instance = toppra.algorithm.TOPPRA(
        constraints, toppra.SplineInterpolator(s, q, bc_type='natural'), gridpoints=s,
        parametrizer='ParametrizeConstAccel')
    sd = instance.compute_parameterization(0.0, 0.0)[1]
    if sd is None:
        return None
    sd = np.maximum(sd, 0.0)
    return float(np.sum(2.0 * np.diff(s) / np.maximum(sd[:-1] + sd[1:], 1e-12)))


def check_trajectory(trajectory, path, vmax, amax):
    """Assert every property a timed rough path must have."""
    t = trajectory.t
    assert np.all(np.isfinite(t)) and t[0] == 0.0 and np.all(np.diff(t) > 0.0)
    steps = np.linalg.norm(np.diff(path, axis=0), axis=1)
    kept = path[np.concatenate([[True], steps > 1e-9])]
    assert_array_equal(trajectory.q, kept)  # through the (de-duplicated) waypoints
    assert_array_equal(trajectory.qd[[0, -1]], 0.0)
    assert np.all(np.abs(trajectory.qd) <= vmax * (1 + 1e-9))
    assert np.all(np.abs(trajectory.qdd) <= amax * (1 + 1e-9))
    assert trajectory.duration <= LOWER_BOUND_FACTOR * lower_bound(path, vmax, amax)


@pytest.mark.parametrize('compiled', [False, pytest.param(True, marks=COMPILED)],
                         ids=['reference', 'compiled'])
def test_a_corner_before_the_last_waypoint_takes_seconds_not_ages(compiled):
    trajectory = time_parameterise(CORNER_PATH, CORNER_VMAX, CORNER_AMAX, compiled=compiled)
    check_trajectory(trajectory, CORNER_PATH, CORNER_VMAX, CORNER_AMAX)
    assert np.all(trajectory.qd[-2] != 0.0)  # moving at the last-but-one waypoint
    assert trajectory.duration < 5.0  # 3.80 s; it was 3e11 s
    # TOPP-RA's greedy pass stops there too (its last interval takes minutes).
    assert toppra_duration(CORNER_PATH, CORNER_VMAX, CORNER_AMAX) > 60.0


def test_rough_paths_are_timed_within_the_limits():
    rng = np.random.default_rng(11)
    for path, vmax, amax in rough_paths(rng, 60):
        trajectory = time_parameterise(path, vmax, amax, compiled=False)
        check_trajectory(trajectory, path, vmax, amax)
        assert quintic_peak_acceleration(trajectory, amax).max() <= 1 + QUINTIC_TOLERANCE


def test_the_passes_are_never_slower_than_toppra():
    """TOPP-RA's greedy pass is ours with no floor: never faster, slower where it stops the arm."""
    rng = np.random.default_rng(12)
    faster = 0
    for path, vmax, amax in rough_paths(rng, 40):
        path = path[np.concatenate([[True], np.linalg.norm(np.diff(path, axis=0), axis=1)
                                    > 1e-9])]
        if len(path) < 3:
            continue
        oracle = toppra_duration(path, vmax, amax)
        if oracle is None:
            continue
        ours = plain_duration(path, vmax, amax)
        # toppra solves its linear programs to a tolerance: up to 0.1 % apart on these paths.
        assert ours <= oracle * (1 + 2e-3)
        faster += ours < oracle * (1 - 1e-2)
    assert faster >= 4  # 7 of these 40 paths: the floors find faster profiles


@COMPILED
def test_compiled_rough_paths_as_the_reference():
    rng = np.random.default_rng(13)
    for path, vmax, amax in rough_paths(rng, 60):
        compiled = time_parameterise(path, vmax, amax, compiled=True)
        reference = time_parameterise(path, vmax, amax, compiled=False)
        check_trajectory(compiled, path, vmax, amax)
        # Rounding only: at a corner where the arm stops, x ~ 1e-18 and sd = sqrt(x) ~ 1e-9.
        assert_allclose(compiled.t, reference.t, rtol=1e-7, atol=1e-6 * reference.duration)
        for name in ('qd', 'qdd'):
            assert_allclose(getattr(compiled, name), getattr(reference, name), rtol=1e-7,
                            atol=1e-6)
