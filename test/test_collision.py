"""
Both links against point obstacles, with a clearance, continuously between samples.

The continuous check is tested as the planner calls it, joint axis first
(:func:`interval_safety_axis_first`): a path of ``m`` samples is passed as ``q_path.T``.
"""

from hypothesis import given, settings
from hypothesis import strategies as st
import numpy as np
from numpy.testing import assert_allclose
import pytest
from trajga_ros.core.validate import FieldError
from trajga_ros.robot.two_link.collision import (
    curvature_bound,
    in_collision,
    interval_safety_axis_first,
    link_coordinates,
    link_distances,
    Scene,
)

from benchmarks.independent_check import path_violations

LENGTHS = np.array([1.0, 1.0])


def test_distances_by_hand():
    q = np.array([0.0, np.pi / 2])        # link 1 along +x to (1, 0), link 2 up to (1, 1)
    obstacles = np.array([[0.5, 0.2], [1.3, 0.5], [2.0, 2.0], [-0.3, 0.4]])
    distances = link_distances(q, LENGTHS, obstacles)
    assert_allclose(distances[0], [0.2, np.hypot(0.3, 0.5), np.hypot(1.0, 2.0), 0.5])
    assert_allclose(distances[1], [0.5, 0.3, np.hypot(1.0, 1.0), 1.3])
    s, f = link_coordinates(q, LENGTHS, obstacles[:1])
    assert_allclose(s[:, 0], [0.5, 0.2])
    assert_allclose(f[:, 0], [0.2, 0.5])


def test_in_collision_uses_the_clearance_for_both_links():
    q = np.array([0.0, np.pi / 2])
    assert in_collision(q, LENGTHS, Scene(np.array([[0.5, 0.05]]), clearance=0.1))
    assert not in_collision(q, LENGTHS, Scene(np.array([[0.5, 0.15]]), clearance=0.1))
    assert in_collision(q, LENGTHS, Scene(np.array([[1.05, 0.5]]), clearance=0.1))   # link 2
    assert not in_collision(q, LENGTHS, Scene(np.zeros((0, 2))))


def test_a_link_that_jumps_over_a_point_between_samples_is_caught():
    """Both samples are 5 cm from the point, but link 1 sweeps over it in between."""
    obstacle = np.array([[0.5 * np.cos(0.1), 0.5 * np.sin(0.1)]])
    q_path = np.array([[0.0, 0.0], [0.2, 0.0]])
    scene = Scene(obstacle, clearance=0.01)
    assert not in_collision(q_path, LENGTHS, scene).any()
    assert not interval_safety_axis_first(q_path.T, LENGTHS, scene)[0]


def test_link_two_sweeping_over_a_point_is_caught():
    """The elbow stays put; link 2 swings through the point (1.5, 0.0) between samples."""
    q_path = np.array([[0.0, -0.3], [0.0, 0.3]])
    scene = Scene(np.array([[1.5, 0.0]]), clearance=0.0)
    assert not in_collision(q_path, LENGTHS, scene).any()
    assert not interval_safety_axis_first(q_path.T, LENGTHS, scene)[0]


def test_motion_well_away_from_obstacles_is_certified():
    q_path = np.stack([np.linspace(0.0, 0.5, 11), np.full(11, 0.5)], axis=1)
    scene = Scene(np.array([[-1.5, 0.5], [0.0, -1.2]]), clearance=0.05)
    assert interval_safety_axis_first(q_path.T, LENGTHS, scene).all()


def test_unreachable_obstacles_are_ignored():
    scene = Scene(np.array([[3.0, 0.0], [0.0, 1.5]]), clearance=0.1)
    assert_allclose(scene.relevant_to(2.0).obstacles, [[0.0, 1.5]])


def test_curvature_bound_bounds_the_second_derivative():
    rng = np.random.default_rng(5)
    for _ in range(50):
        q0, dq = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-0.5, 0.5, 2)
        obstacle = rng.uniform(-2, 2, (1, 2))
        t = np.linspace(0, 1, 2001)
        s, f = link_coordinates(q0 + t[:, None] * dq, LENGTHS, obstacle)
        dphi = np.array([dq[0], dq[0] + dq[1]])
        bound = np.array([curvature_bound(dphi, LENGTHS, np.hypot(*obstacle.T), j)[0]
                          for j in range(2)])
        for values in (s, f):
            second = np.gradient(np.gradient(values[:, :, 0], t, axis=0), t, axis=0)[5:-5]
            assert np.all(np.abs(second).max(axis=0) <= bound + 1e-6)


@settings(max_examples=200, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), clearance=st.sampled_from([0.0, 0.01, 0.1]))
def test_certified_intervals_pass_a_dense_independent_check(seed, clearance):
    """The certificate is conservative: never certify a motion that collides."""
    rng = np.random.default_rng(seed)
    q0 = rng.uniform(-np.pi, np.pi, 2)
    q_path = np.stack([q0, q0 + rng.uniform(-0.3, 0.3, 2)])
    obstacles = rng.uniform(-2, 2, (3, 2))
    safe = interval_safety_axis_first(q_path.T, LENGTHS, Scene(obstacles, clearance))[0]
    if safe:
        assert path_violations(q_path, LENGTHS, obstacles, clearance) == (0, 0)


@pytest.mark.parametrize('clearance', [0.0, 0.005])
def test_certificate_is_not_much_more_cautious_than_needed(clearance):
    """A straight arm that stops 1 cm short of a point is certified; one that passes it is not."""
    scene = Scene(np.array([[0.0, 1.5]]), clearance=clearance)
    stop = np.pi / 2 - np.radians(0.4)            # 1.5 m * sin(0.4 deg) = 1.05 cm short
    short = np.stack([np.linspace(0.0, stop, 81), np.zeros(81)], axis=1)
    assert interval_safety_axis_first(short.T, LENGTHS, scene).all()
    through = np.stack([np.linspace(0.0, np.pi / 2 + np.radians(0.4), 81), np.zeros(81)],
                       axis=1)
    assert not interval_safety_axis_first(through.T, LENGTHS, scene).all()


def test_nan_is_never_certified():
    q_path = np.array([[0.0, 0.5], [np.nan, 0.5]])
    assert not interval_safety_axis_first(q_path.T, LENGTHS, Scene(np.array([[0.0, -1.5]])))[0]
    assert not interval_safety_axis_first(q_path.T, LENGTHS, Scene(np.zeros((0, 2))))[0]


def test_a_population_is_checked_path_by_path():
    """The planner checks a whole population at once: the same answers as one path at a time."""
    rng = np.random.default_rng(7)
    steps = rng.uniform(-0.05, 0.05, (2, 6, 31))
    q = rng.uniform(0.0, np.pi, (2, 6, 1)) + np.cumsum(steps, axis=-1)   # joint-first
    scene = Scene(rng.uniform(-2.0, 2.0, (20, 2)), clearance=0.02)
    whole = interval_safety_axis_first(q, LENGTHS, scene)
    assert whole.shape == (6, 30) and 0 < whole.sum() < whole.size
    for i in range(6):
        np.testing.assert_array_equal(interval_safety_axis_first(q[:, i], LENGTHS, scene),
                                      whole[i])


def test_the_joint_axis_must_come_first():
    with pytest.raises(ValueError, match='joint axis first'):
        interval_safety_axis_first(np.zeros((5, 2)), LENGTHS, Scene(np.zeros((0, 2))))


@pytest.mark.parametrize('kwargs', [{'obstacles': [[np.nan, 0.0]]},
                                    {'obstacles': [[0.0, 0.0]], 'clearance': -0.1}])
def test_bad_scenes_are_refused(kwargs):
    with pytest.raises(FieldError, match='obstacles|clearance'):
        Scene(**kwargs)


def test_a_scene_takes_any_array_of_pairs():
    assert Scene(np.array([0.5, 1.0, -0.5, 1.0])).obstacles.shape == (2, 2)
    assert Scene([]).obstacles.shape == (0, 2)
    with pytest.raises(FieldError, match='obstacles must be a list of'):
        Scene(np.zeros(3))


# --- long intervals are halved, not rejected (issue 12) ---------------------------------------

def test_halving_certifies_long_free_intervals_and_never_a_colliding_one():
    """Random long joint motions among the paper's four obstacles, against the dense check."""
    rng = np.random.default_rng(3)
    scene = Scene(np.array([[-1.2, 1.1], [-0.6, 1.5], [0.4, 1.5], [1.2, 1.2]]), 0.01)
    q = rng.uniform(0.0, np.pi, (2, 300, 2))
    plain = interval_safety_axis_first(q, LENGTHS, scene)[:, 0]
    halved = interval_safety_axis_first(q, LENGTHS, scene, subdivisions=6)[:, 0]
    free = np.array([path_violations(q[:, i].T, LENGTHS, scene.obstacles, 0.01) == (0, 0)
                     for i in range(300)])
    assert np.all(halved >= plain)                       # halving only adds certificates
    assert not np.any(halved & ~free)                    # and never a false one
    assert plain.sum() < 0.5 * free.sum() < halved.sum()  # the plain check misses most


def test_an_interval_proven_to_collide_is_not_halved(monkeypatch: pytest.MonkeyPatch) -> None:
    """Link 1 sweeps over a point inside its length: proven at once, no halving."""
    from trajga_ros.robot.two_link import collision

    calls = []
    verdicts = collision._verdicts
    monkeypatch.setattr(collision, '_verdicts', lambda *a: calls.append(1) or verdicts(*a))
    q = np.array([[0.2, 1.4], [0.5, 0.5]])[:, None, :]   # theta1 sweeps over 45 deg
    scene = Scene(np.array([[0.5, 0.5]]), 0.0)           # 0.71 m out along 45 deg
    assert not interval_safety_axis_first(q, LENGTHS, scene, subdivisions=6)[0, 0]
    assert len(calls) == 2                                # the check, then the proof
