"""
Cancel and preemption of a goal while it EXECUTES (no replanning in progress), in one process.

The planner and the fake arm run in-process, the fake arm in real time (about 3 s of motion);
once the arm has gone a third of the way the client cancels the goal, or sends a newer one
from the arm's state, with and without ``replan``. The goal must send one stop within the
acceleration limits along the path it executes: every point of the stop, and every joint state
of the arm, lies on that path (the controller's quintics through the trajectory the client
received, evaluated here on their own), the arm comes to rest at the stop's last point, the
clearance is kept (the independent checker), and nothing more is sent; a newer goal plans from
where the stop ends and sends its plan once the arm rests there. Every bound on time is a
liveness bound.
"""

from __future__ import annotations

from action_msgs.msg import GoalStatus
import numpy as np
import pytest
from support.replanning import OBSTACLE, replanning_goal, start_goal, TARGET
from support.ros_checks import independent_violations
from support.ros_graph import RosGraph
from support.waiting import wait_for
from trajectory_msgs.msg import JointTrajectory
from trajga_ros.robot.two_link.kinematics import TwoLinkArm

pytestmark = pytest.mark.timeout(120)

ARM = TwoLinkArm()
CLEARANCE = 0.02                                           # config/planner.yaml
MAX_ACCELERATION = 2.0                                     # config/planner.yaml, rad/s^2
Q_TARGET = ARM.inverse(np.array(TARGET))
SETTINGS = {'seed': 1, 'max_planning_time': 10.0}
#: rad: a configuration this close to the executed path's curve is on it (the curve is sampled
#: every 1e-4 rad or so; the fake arm plays a stop's own quintics between its points).
ON_PATH = 1e-3
REPLAN = pytest.mark.parametrize('replan', [False, True], ids=['plain', 'replan'])


def points(msg: JointTrajectory) -> tuple[np.ndarray, ...]:
    """Return a trajectory's times (s), positions, velocities and accelerations (rad...)."""
    t = np.array([p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in msg.points])
    q, qd, qdd = (np.array([getattr(p, name) for p in msg.points], float)
                  for name in ('positions', 'velocities', 'accelerations'))
    return t, q, qd, qdd


def controller_curve(msg: JointTrajectory, per_segment: int = 200) -> np.ndarray:
    """
    Sample the quintics a joint_trajectory_controller plays between the points, (n, dof).

    On a segment of ``T`` s from ``(p0, v0, a0)`` to ``(p1, v1, a1)``: ``p(s) = p0 + v0 s +
    a0 s^2 / 2 + c3 s^3 + c4 s^4 + c5 s^5`` with the textbook boundary coefficients.
    """
    t, q, qd, qdd = points(msg)
    T = np.diff(t)[:, None]
    p0, p1, v0, v1, a0, a1 = q[:-1], q[1:], qd[:-1], qd[1:], qdd[:-1], qdd[1:]
    c3 = (20 * (p1 - p0) - (8 * v1 + 12 * v0) * T - (3 * a0 - a1) * T ** 2) / (2 * T ** 3)
    c4 = (30 * (p0 - p1) + (14 * v1 + 16 * v0) * T + (3 * a0 - 2 * a1) * T ** 2) / (2 * T ** 4)
    c5 = (12 * (p1 - p0) - 6 * (v1 + v0) * T - (a0 - a1) * T ** 2) / (2 * T ** 5)
    s = np.linspace(0.0, 1.0, per_segment, endpoint=False)[None, :, None] * T[:, None, :]
    coefficients = (p0, v0, a0 / 2, c3, c4, c5)
    sampled = sum(c[:, None, :] * s ** k for k, c in enumerate(coefficients))
    return np.vstack([sampled.reshape(-1, q.shape[1]), q[-1:]])


def off_path(curve: np.ndarray, q: np.ndarray) -> float:
    """Return the largest distance (rad, Euclidean) of the configurations ``q`` from ``curve``."""
    q = np.atleast_2d(q)
    worst = 0.0
    for chunk in np.array_split(q, max(1, len(q) // 50)):
        gaps = np.linalg.norm(chunk[:, None, :] - curve[None, :, :], axis=2).min(axis=1)
        worst = max(worst, float(gaps.max()))
    return worst


def arm_states(client: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Return the fake arm's states the client received: stamps (s), positions, velocities."""
    with client.lock:
        msgs = [msg for _, msg in client.joint_states]
    stamps = np.array([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec for m in msgs])
    return (stamps, np.array([m.position for m in msgs]),
            np.array([m.velocity for m in msgs]))


def mean_acceleration(stamps: np.ndarray, velocities: np.ndarray, window: float = 0.1) -> float:
    """
    Return the largest mean acceleration (rad/s^2) of a joint over ``window`` s of states.

    Over one 10 ms step the fake arm's stamps jitter by a good part of the step; over 0.1 s the
    mean is within a few per cent, and never above the largest acceleration.
    """
    later = np.searchsorted(stamps, stamps + window)
    valid = later < len(stamps)
    first, last = np.flatnonzero(valid), later[valid]
    change = np.abs(velocities[last] - velocities[first])
    return float(np.max(change / (stamps[last] - stamps[first])[:, None]))


def check_the_stop(plan: JointTrajectory, stop: JointTrajectory, arm: object,
                   client: object, goal_tolerance: float) -> None:
    """Check the stop: stamped, on the plan's path, within the limits, the arm at its end."""
    assert stop.header.stamp.sec > 0  # taken up where the arm is, at the state's time
    _, q, qd, qdd = points(stop)
    assert np.all(qd[-1] == 0.0) and len(q) >= 2
    curve = controller_curve(plan)
    assert off_path(curve, q) <= ON_PATH
    # Its first points go on along the plan (the state's age): as the plan, at the limits.
    assert np.max(np.abs(qdd)) <= 1.001 * MAX_ACCELERATION
    assert wait_for(lambda: not arm.playing, 10.0)
    assert np.max(np.abs(arm.state.q - q[-1])) <= goal_tolerance
    assert np.max(np.abs(q[-1] - Q_TARGET)) > 0.1  # stopped short of the target
    # Every state of the arm lies on the path it executed; it decelerated within the limits.
    stamps, states, velocities = arm_states(client)
    moved = np.max(np.abs(states - states[0]), axis=1) > 0.0
    assert off_path(curve, states[moved]) <= ON_PATH
    assert mean_acceleration(stamps, velocities) <= 1.1 * MAX_ACCELERATION


@REPLAN
def test_a_cancel_while_executing_stops_the_arm_along_its_path(ros_graph: RosGraph,
                                                                replan: bool) -> None:
    planner, arm, client, record = start_goal(ros_graph, SETTINGS, replan=replan)
    record.wait_feedback(lambda f: f.state == 'EXECUTING' and f.progress >= 0.3)
    assert arm.playing
    record.cancel()
    status, result = record.result(10.0)
    assert status == GoalStatus.STATUS_CANCELED, result.outcome
    reason = result.outcome.reason
    assert result.outcome.name == 'CANCELED' and not result.executed and result.replans == 0
    assert reason.startswith('canceled by the client at '), reason
    assert ('% of the execution: the arm was stopped along its path within the acceleration '
            'limits (at rest in ') in reason
    assert 'nothing more is sent' in reason
    assert wait_for(lambda: len(client.trajectories) == 2), 'no stop was sent'
    plan, stop = client.trajectories
    check_the_stop(plan, stop, arm, client, planner.settings.goal_tolerance)
    _, states, _ = arm_states(client)
    assert independent_violations(states, [OBSTACLE], CLEARANCE) == (0, 0)
    client.next_states(25)  # a trajectory sent before these states would have arrived
    assert len(client.trajectories) == 2
    assert (arm.accepted_count, arm.rejected_count) == (2, 0) and not arm.playing
    # The node serves on: a next goal from where the arm stopped arrives.
    status, result = client.send_goal(replanning_goal(replan=replan)).result(60.0)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.outcome
    assert np.max(np.abs(arm.state.q - Q_TARGET)) <= planner.settings.goal_tolerance


@REPLAN
def test_a_newer_goal_preempts_an_executing_goal_and_starts_where_its_stop_ends(
        ros_graph: RosGraph, replan: bool) -> None:
    planner, arm, client, first = start_goal(ros_graph, SETTINGS, replan=replan)
    first.wait_feedback(lambda f: f.state == 'EXECUTING' and f.progress >= 0.3)
    assert arm.playing
    second = client.send_goal(replanning_goal(replan=replan))
    status, result = first.result(10.0)
    assert status == GoalStatus.STATUS_ABORTED and result.outcome.name == 'PREEMPTED'
    reason = result.outcome.reason
    assert reason.startswith(f'preempted by a newer goal (request {result.request_id + 1}) '
                             f'at '), reason
    assert 'the arm was stopped along its path within the acceleration limits' in reason
    assert not result.executed
    status, newer = second.result(60.0)
    assert status == GoalStatus.STATUS_SUCCEEDED, newer.outcome
    assert newer.executed and newer.replans == 0
    assert newer.request_id == result.request_id + 1
    assert np.max(np.abs(arm.state.q - Q_TARGET)) <= planner.settings.goal_tolerance
    assert len(client.trajectories) == 3
    assert (arm.accepted_count, arm.rejected_count) == (3, 0)
    plan, stop, sent = client.trajectories
    # The newer plan starts where the stop ends, and was sent once the arm rested there.
    end = np.array(stop.points[-1].positions)
    assert np.max(np.abs(np.array(sent.points[0].positions) - end)) <= 1e-9
    assert [p.positions for p in sent.points] == [p.positions for p in newer.trajectory.points]
    # At rest as the execution monitor has it: within goal_tolerance and slower than 0.01 rad/s.
    _, states, velocities = arm_states(client)
    rested = (np.max(np.abs(states - end), axis=1) <= planner.settings.goal_tolerance) \
        & (np.max(np.abs(velocities), axis=1) <= 0.01)
    assert rested.any(), 'the arm never rested where the stop ends'
    curve = controller_curve(plan)
    before = np.flatnonzero(rested)[0]  # the states up to the rest: on the preempted path
    assert off_path(curve, states[:before + 1]) <= ON_PATH
    assert off_path(curve, np.array([p.positions for p in stop.points])) <= ON_PATH
    assert independent_violations(states, [OBSTACLE], CLEARANCE) == (0, 0)
