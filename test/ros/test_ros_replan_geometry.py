"""
Tests of replanning's pure parts: the controller's curve, the remainder check, the stops.

No graph: trajectories from the core's time parameterisation, the fake arm's playback as the
controller, the independent checker (benchmarks/independent_check.py) as the judge.
"""

from __future__ import annotations

import time

import numpy as np
from numpy.testing import assert_allclose
import pytest
from support.ros_checks import independent_violations
from trajga_ros.control.execution_monitor import (
    Execution,
    ExecutionLimits,
    ExecutionMonitor,
    polyline_distance,
)
from trajga_ros.control.playback import JointSample, Playback
from trajga_ros.control.replan_brake import braking_along, braking_straight, path_rate
from trajga_ros.control.replan_curve import (
    check_remainder,
    CHORD_MARGIN,
    ControllerCurve,
    locate,
    MAX_STEP,
    peak_acceleration,
    quintic_coefficients,
)
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import time_parameterise, Trajectory
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.ros.execution.execution import Braking, ExecutionFollower, Executions, GoalRun
from trajga_ros.ros.execution.replan_stop import locate_time, plan_stop, ReplanListener

pytestmark = pytest.mark.timeout(60)

ARM = TwoLinkArm()
AMAX = np.array([2.0, 2.0])
CLEARANCE = 0.02
#: A curved joint path from the paper's start towards its target.
PATH = np.array([[0.09, 0.70], [0.6, 1.3], [1.3, 1.6], [2.0, 1.2], [2.59, 0.876]])
TRAJECTORY = time_parameterise(PATH, 1.0, AMAX)


def playback(trajectory: Trajectory) -> Playback:
    arrays = trajectory
    return Playback(arrays, JointSample(trajectory.q[0], trajectory.qd[0], trajectory.qdd[0]))


def played(trajectory: Trajectory, count: int = 3000) -> tuple[np.ndarray, np.ndarray,
                                                                 np.ndarray]:
    """Sample the controller's playback of ``trajectory`` densely: q, qd, qdd."""
    play = playback(trajectory)
    samples = [play.sample(t)[0] for t in np.linspace(0.0, trajectory.duration, count)]
    return (np.array([s.q for s in samples]), np.array([s.qd for s in samples]),
            np.array([s.qdd for s in samples]))


CURVE = ControllerCurve.build(TRAJECTORY, ARM.link_lengths)


def test_the_curve_is_the_controllers_interpolation_densely_sampled() -> None:
    play = playback(TRAJECTORY)
    for t, q in zip(CURVE.t[:-1], CURVE.q[:-1]):
        assert_allclose(play.sample(t)[0].q, q, atol=1e-9)
    assert_allclose(CURVE.q[[0, -1]], TRAJECTORY.q[[0, -1]], atol=1e-12)
    assert np.all(np.diff(CURVE.t) > 0)
    assert np.max(np.abs(np.diff(CURVE.q, axis=0))) <= MAX_STEP + 1e-12
    # The polyline through the samples stays within the margin of the curve (end-effector and
    # elbow, measured against the dense playback).
    q, _, _ = played(TRAJECTORY, 6000)
    t = np.linspace(0.0, TRAJECTORY.duration, 6000)
    chord = np.array([np.interp(t, CURVE.t, CURVE.q[:, j]) for j in range(2)]).T
    for a, b in ((ARM.joint_positions(q), ARM.joint_positions(chord)),):
        assert np.max(np.linalg.norm(a - b, axis=-1)) <= CHORD_MARGIN


def test_peak_acceleration_is_exact_for_every_segment() -> None:
    c = quintic_coefficients(TRAJECTORY)
    span = np.diff(TRAJECTORY.t)
    peak = peak_acceleration(c, span)
    for i, T in enumerate(span):
        s = np.linspace(0.0, T, 2001)[:, None]
        acc = 2 * c[2, i] + s * (6 * c[3, i] + s * (12 * c[4, i] + s * 20 * c[5, i]))
        assert np.all(np.abs(acc).max(axis=0) <= peak[i] + 1e-9)
        assert np.all(np.abs(acc).max(axis=0) >= peak[i] - 1e-4 * max(1.0, peak[i].max()))


def test_locate_finds_the_arm_and_its_tracking_error() -> None:
    k = len(CURVE) // 2
    index, error = locate(CURVE, CURVE.q[k])
    assert index == k and error == pytest.approx(0.0, abs=1e-12)
    pushed = CURVE.q[k] + [0.0, 0.05]
    index, error = locate(CURVE, pushed, since=k - 3)
    assert abs(index - k) <= 5 and 0.03 < error <= 0.05 + 1e-12
    assert locate_time(CURVE, CURVE.q[k], k) == pytest.approx(CURVE.t[k], abs=1e-9)


def test_the_remainder_ahead_is_blocked_but_the_part_behind_is_not_checked() -> None:
    k = len(CURVE) // 3
    clear = Scene(np.zeros((0, 2)), CLEARANCE)
    assert check_remainder(CURVE, k, CURVE.q[k], clear).safe
    ahead = ARM.forward(CURVE.q[2 * len(CURVE) // 3])
    behind = ARM.forward(CURVE.q[k // 3])
    verdict = check_remainder(CURVE, k, CURVE.q[k], Scene(np.array([ahead]), CLEARANCE))
    assert not verdict.safe and not verdict.touching
    assert CURVE.t[k] < verdict.blocked_at <= CURVE.t[2 * len(CURVE) // 3]
    # The independent checker agrees that the rest collides with it, and not with the other.
    assert independent_violations(CURVE.q[k:], [ahead], CLEARANCE) != (0, 0)
    assert independent_violations(CURVE.q[k:], [behind], CLEARANCE) == (0, 0)
    assert check_remainder(CURVE, k, CURVE.q[k], Scene(np.array([behind]), CLEARANCE)).safe
    here = ARM.forward(CURVE.q[k])
    touching = check_remainder(CURVE, k, CURVE.q[k], Scene(np.array([here]), CLEARANCE))
    assert touching.touching and not touching.safe


def check_stop(stop: Trajectory, q0: np.ndarray, qd0: np.ndarray) -> None:
    """At the arm's state first, at rest last, within the limits at the points and between."""
    assert_allclose(stop.q[0], q0, atol=1e-6)
    assert_allclose(stop.qd[0], qd0, atol=1e-6)
    assert np.all(stop.qd[-1] == 0.0) and np.all(np.diff(stop.t) > 0)
    # The limits, or the executing curve's own peak where the controller's quintic of the
    # planned trajectory overshoots them (by a few 0.1 %).
    limit = np.maximum(AMAX, np.abs(CURVE.qdd).max(axis=0)) + 1e-9
    assert np.all(np.abs(stop.qdd) <= limit), np.abs(stop.qdd).max(axis=0)
    q, qd, qdd = played(stop)
    assert np.all(np.abs(qdd) <= limit + 1e-6), np.abs(qdd).max(axis=0)
    # Never faster than the velocity limit (or the curve's own overshoot of it).
    assert np.all(np.abs(qd) <= np.maximum(1.0, np.abs(CURVE.qd).max(axis=0)) + 1e-6)
    assert np.all(qd[-1] == 0.0)


@pytest.mark.parametrize('fraction', [0.2, 0.5, 0.8])
def test_the_stop_along_the_path_respects_the_limits_stays_on_it_and_ends_at_rest(
        fraction: float) -> None:
    k = int(fraction * len(CURVE))
    stop = braking_along(CURVE, CURVE.t[k], AMAX)
    check_stop(stop, CURVE.q[k], CURVE.qd[k])
    q, _, _ = played(stop)
    # On the path: every configuration of the stop is on the curve ahead of the arm.
    for x in q[::50]:
        index, error = locate(CURVE, x, since=k)
        assert error <= 1e-3
    # It stops within the braking distance v^2 / (2 a) (at 90 % of a) along the path.
    travelled = np.sum(np.linalg.norm(np.diff(stop.q, axis=0), axis=1))
    speed = np.linalg.norm(CURVE.qd[k])
    assert 0.0 < travelled <= speed ** 2 / (2 * 0.9 * AMAX.min()) * np.sqrt(2) + 1e-6


def test_a_stop_along_the_path_at_a_slower_rate_or_at_rest() -> None:
    k = len(CURVE) // 2
    slow = braking_along(CURVE, CURVE.t[k], AMAX, rate=0.5)
    fast = braking_along(CURVE, CURVE.t[k], AMAX, rate=1.0)
    assert slow.duration < fast.duration
    check_stop(slow, CURVE.q[k], 0.5 * CURVE.qd[k])
    still = braking_along(CURVE, CURVE.t[k], AMAX, rate=0.0)
    assert len(still.t) == 1 and np.all(still.qd == 0.0)
    assert path_rate(CURVE.qd[k], 0.5 * CURVE.qd[k]) == pytest.approx(0.5)
    assert path_rate(CURVE.qd[k], None) == 1.0


def test_a_stop_from_an_older_state_goes_on_along_the_path_before_it_brakes() -> None:
    k = len(CURVE) // 2
    late = braking_along(CURVE, CURVE.t[k], AMAX, cruise=0.1)
    check_stop(late, CURVE.q[k], CURVE.qd[k])
    # Until 0.1 s it is the executing trajectory itself (the arm went on meanwhile).
    play = playback(late)
    for t in np.linspace(0.0, 0.1, 11):
        assert_allclose(play.sample(t)[0].q, CURVE.sample(CURVE.t[k] + t)[0], atol=1e-4)
    assert late.duration > 0.1
    assert_allclose(play.sample(0.1)[0].qd, CURVE.sample(CURVE.t[k] + 0.1)[1], atol=1e-3)


def test_the_straight_stop_respects_the_limits_and_ends_at_rest() -> None:
    q0, qd0 = np.array([1.0, 1.0]), np.array([0.8, -0.5])
    stop = braking_straight(q0, qd0, AMAX)
    check_stop(stop, q0, qd0)
    assert stop.duration == pytest.approx(0.4)
    assert_allclose(stop.q[-1], q0 + qd0 * 0.2)
    late = braking_straight(q0, qd0, AMAX, cruise=0.05)
    check_stop(late, q0, qd0)
    assert late.duration == pytest.approx(0.45)
    assert_allclose(late.q[1], q0 + qd0 * 0.05)
    assert_allclose(late.q[-1], q0 + qd0 * 0.25)


def test_plan_stop_checks_the_stop_against_the_scene() -> None:
    k = len(CURVE) // 3
    q, qd = CURVE.q[k], CURVE.qd[k]
    far = Scene(np.array([ARM.forward(CURVE.q[-1])]), CLEARANCE)
    stop = plan_stop(CURVE, k, 0.0, q, qd, AMAX, far)
    assert stop.along and stop.safe and not stop.touching
    # An obstacle on the stop itself: not safe, though the arm is clear now.
    on_stop = Scene(np.array([ARM.forward(stop.trajectory.q[-1])]), CLEARANCE)
    blocked = plan_stop(CURVE, k, 0.0, q, qd, AMAX, on_stop)
    assert not blocked.safe and not blocked.touching
    off = plan_stop(CURVE, k, 0.1, q + [0.0, 0.1], qd, AMAX, far)
    assert not off.along and off.safe


def test_the_listener_coalesces_a_storm_into_the_latest() -> None:
    listener = ReplanListener()
    for received in np.arange(100) * 0.01:
        listener.on_obstacles(float(received))
    assert listener.wait(0.0) == pytest.approx(0.99)
    listener.on_joint_state(1.0)
    assert listener.wait(0.0) is None


def test_the_stop_being_played_is_known_until_another_trajectory_is_sent() -> None:
    executions = Executions()
    stop = braking_straight(PATH[1], np.array([0.5, -0.5]), AMAX)
    follower = ExecutionFollower(1, stop, 0.0, ExecutionLimits(), ('j1', 'j2'))
    executions.sent(1, 'replanning stop', follower, Braking(stop, time.monotonic()))
    assert_allclose(executions.braking.rest, stop.q[-1], atol=0.0)
    assert executions.current is follower
    executions.sent(2, 'plan_trajectory', None)  # another trajectory: no longer the stop
    assert executions.braking is None and follower.stopped[0] is Outcome.PREEMPTED
    executions.sent(3, 'replanning stop', None, Braking(stop, time.monotonic() - 10.0))
    assert executions.braking is None  # played out long ago: the arm's state is the rest


def test_a_goal_interrupted_sends_nothing_more() -> None:
    run, sent = GoalRun(goal_handle=None), []
    follower = ExecutionFollower(1, TRAJECTORY, 0.0, ExecutionLimits(), ('j1', 'j2'))
    assert run.send(lambda: sent.append(1) or follower) is follower
    run.interrupt(Outcome.CANCELED, 'canceled by the client')
    assert follower.stopped == (Outcome.CANCELED, 'canceled by the client')
    assert run.send(lambda: sent.append(2) or follower) is None and sent == [1]


def test_the_monitor_fails_an_arm_that_leaves_its_path_once_moving() -> None:
    limits = ExecutionLimits(max_tracking_error=0.05)
    monitor = ExecutionMonitor(TRAJECTORY.t, TRAJECTORY.q, 0.0, limits)
    assert monitor.update(0.0, TRAJECTORY.q[0] + [0.2, 0.0], [0.0, 0.0]).state \
        is Execution.RUNNING  # not moving yet: the start offset is another failure's
    k = len(CURVE) // 2
    assert monitor.update(0.5, CURVE.q[k], CURVE.qd[k]).state is Execution.RUNNING
    verdict = monitor.update(0.6, CURVE.q[k] + [0.0, 0.08], CURVE.qd[k])
    assert verdict.state is Execution.FAILED and verdict.deviated
    assert 'left its trajectory' in verdict.reason and 'max_tracking_error 0.05' in verdict.reason
    assert polyline_distance(np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([0.5, 0.3])) \
        == pytest.approx(0.3)


def test_the_replanning_figure_is_drawn(tmp_path: object) -> None:
    pytest.importorskip('matplotlib')
    from trajga_ros.viz.replanning import write_replanning_figure

    k = len(CURVE) // 3
    stop = braking_along(CURVE, CURVE.t[k], AMAX)
    new = time_parameterise(np.array([stop.q[-1], [2.0, 0.5], PATH[-1]]), 1.0, AMAX)
    trial = {'original': CURVE.q.tolist(), 'obstacle': ARM.forward(CURVE.q[2 * k]).tolist(),
             'stop': stop.q[-1].tolist(), 'new': new.q.tolist(),
             'executed': np.vstack([CURVE.q[k:k + 5], new.q]).tolist()}
    path = write_replanning_figure(tmp_path / 'replanning.png', trial, [(-0.2, 1.5)], CLEARANCE)
    assert path.stat().st_size > 10_000
