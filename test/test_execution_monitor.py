"""The execution monitor on made-up joint-state streams: arrival, refusal, lag, progress."""

import numpy as np
import pytest
from trajga_ros.control.execution_monitor import Execution, ExecutionLimits, ExecutionMonitor

TIMES = np.linspace(0.0, 2.0, 21)
POSITIONS = np.stack([np.linspace(0.0, 1.0, 21), np.linspace(0.5, 0.2, 21)], axis=1)
LIMITS = ExecutionLimits(goal_tolerance=0.01, rest_velocity=0.01, start_timeout=0.5,
                         arrival_margin=1.0)


def play(monitor, states, rate=50.0, t0=10.0, with_velocities=True):
    """Feed states (positions per step) at ``rate`` Hz from ``t0``; return the last verdict."""
    verdict = monitor.verdict
    for i, q in enumerate(states):
        now = t0 + i / rate
        previous = states[i - 1] if i else q
        velocity = (np.asarray(q) - previous) * rate if with_velocities else None
        verdict = monitor.update(now, q, velocity)
        if verdict.state is not Execution.RUNNING:
            return verdict, now
    return verdict, t0 + len(states) / rate


def following(duration_scale=1.0, rest=0.5, rate=50.0):
    """States of an arm that follows the trajectory (linear interpolation), then rests."""
    t = np.arange(0.0, TIMES[-1] * duration_scale + rest, 1.0 / rate)
    along = np.clip(t / duration_scale, 0.0, TIMES[-1])
    return np.stack([np.interp(along, TIMES, POSITIONS[:, j]) for j in range(2)], axis=1)


@pytest.mark.parametrize('with_velocities', [True, False])
def test_an_arm_that_follows_and_stops_arrives(with_velocities):
    monitor = ExecutionMonitor(TIMES, POSITIONS, sent_at=10.0, limits=LIMITS)
    verdict, when = play(monitor, following(), with_velocities=with_velocities)
    assert verdict.state is Execution.ARRIVED
    assert verdict.progress == 1.0
    assert 10.0 + TIMES[-1] - 0.05 <= when <= 10.0 + TIMES[-1] + 0.2


def test_an_arm_passing_the_goal_at_speed_has_not_arrived_yet():
    monitor = ExecutionMonitor([0.0, 1.0], [[0.0, 0.0], [1.0, 0.0]], sent_at=0.0, limits=LIMITS)
    assert monitor.update(0.5, [1.0, 0.0], [2.0, 0.0]).state is Execution.RUNNING
    assert monitor.update(0.6, [1.0, 0.0], [0.0, 0.0]).state is Execution.ARRIVED


def test_an_arm_that_never_moves_did_not_start():
    monitor = ExecutionMonitor(TIMES, POSITIONS, sent_at=10.0, limits=LIMITS)
    verdict, when = play(monitor, [POSITIONS[0]] * 100)
    assert verdict.state is Execution.FAILED
    assert 'did not start moving' in verdict.reason
    assert when == pytest.approx(10.0 + LIMITS.start_timeout, abs=0.05)


def test_no_joint_states_at_all_is_reported_as_such():
    monitor = ExecutionMonitor(TIMES, POSITIONS, sent_at=10.0, limits=LIMITS)
    assert monitor.tick(10.4).state is Execution.RUNNING
    verdict = monitor.tick(10.6)
    assert verdict.state is Execution.FAILED and 'no joint_states' in verdict.reason


def test_a_slow_arm_misses_the_deadline_with_the_distance_left():
    monitor = ExecutionMonitor(TIMES, POSITIONS, sent_at=10.0, limits=LIMITS)
    verdict, when = play(monitor, following(duration_scale=3.0))
    assert verdict.state is Execution.FAILED
    assert 'did not arrive' in verdict.reason and 'deg from the goal' in verdict.reason
    assert when == pytest.approx(monitor.deadline, abs=0.05)
    assert 0.0 < verdict.progress < 1.0


def test_an_arm_stuck_halfway_shows_a_stuck_progress():
    monitor = ExecutionMonitor(TIMES, POSITIONS, sent_at=10.0, limits=LIMITS)
    states = following()[:50]  # one second of motion, then stuck
    states = np.concatenate([states, np.repeat(states[-1:], 60, axis=0)])
    verdict, _ = play(monitor, states)
    assert verdict.state is Execution.RUNNING
    assert verdict.progress == pytest.approx(0.5, abs=0.06)
    assert monitor.tick(monitor.deadline + 0.01).state is Execution.FAILED


def test_a_trajectory_to_where_the_arm_already_is_arrives_at_once():
    monitor = ExecutionMonitor([0.0], [[0.3, 0.4]], sent_at=0.0, limits=LIMITS)
    assert monitor.update(0.01, [0.3, 0.4], [0.0, 0.0]).state is Execution.ARRIVED


def test_bad_states_are_ignored_and_the_verdict_is_final():
    monitor = ExecutionMonitor([0.0], [[0.3, 0.4]], sent_at=0.0, limits=LIMITS)
    assert monitor.update(0.01, [np.nan, 0.4]).state is Execution.RUNNING
    assert monitor.update(0.02, [0.3]).state is Execution.RUNNING
    assert monitor.update(0.03, [0.3, 0.4], [0.0, 0.0]).state is Execution.ARRIVED
    assert monitor.tick(100.0).state is Execution.ARRIVED


def test_waypoints_must_match():
    with pytest.raises(ValueError, match='same, non-empty'):
        ExecutionMonitor([0.0, 1.0], [[0.0, 0.0]], sent_at=0.0)
