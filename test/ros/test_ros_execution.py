"""Tests of ros.execution.execution and node_settings: following an execution, no graph."""

from __future__ import annotations

import threading
import time
from types import SimpleNamespace

import numpy as np
import pytest
from support.urdfs import other_arm_urdf
from support.waiting import wait_for
from trajga_ros.control.execution_monitor import Execution, ExecutionLimits
from trajga_ros.control.replan_curve import ControllerCurve, locate
from trajga_ros.core.outcome import Outcome
from trajga_ros.core.timing import time_parameterise
from trajga_ros.io.urdf import parse_arm
from trajga_ros.robot.two_link.collision import Scene
from trajga_ros.ros.execution.execution import ExecutionFollower, Executions, GoalRun
from trajga_ros.ros.execution.replan_stop import halt
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.planner.node_settings import NodeSettings
from trajga_ros.ros.support.parameters import defaults, PLANNER_PARAMETERS, PlannerSettings

pytestmark = pytest.mark.timeout(30)

NAMES = ('joint1', 'joint2')
TRAJECTORY = time_parameterise(np.array([[0.1, 0.7], [0.6, 0.9], [1.0, 1.2]]), 1.0, 2.0)
LIMITS = ExecutionLimits(goal_tolerance=0.01, start_timeout=0.5, arrival_margin=0.5)


class Clock:
    """A hand-moved monotonic clock (s)."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def follower(clock: Clock, signs: tuple[int, int] = (1, 1)) -> ExecutionFollower:
    return ExecutionFollower(7, TRAJECTORY, clock.now, LIMITS, NAMES, signs, clock=clock)


def state(q: np.ndarray, qd: np.ndarray, signs: tuple[int, int] = (1, 1)) -> object:
    return conversions.joint_state(NAMES, np.asarray(q) * signs, np.asarray(qd) * signs)


def play(run: ExecutionFollower, clock: Clock, signs: tuple[int, int] = (1, 1)) -> None:
    """Feed the trajectory's own waypoints as the arm's states, at their times."""
    start = clock.now
    for t, q, qd in zip(TRAJECTORY.t, TRAJECTORY.q, TRAJECTORY.qd):
        clock.now = start + float(t) + 0.01
        run.on_joint_state(state(q, qd, signs), clock.now)


@pytest.mark.parametrize('signs', [(1, 1), (-1, 1)], ids=['urdf_z', 'urdf_minus_z'])
def test_an_arm_that_follows_the_trajectory_arrives(signs: tuple[int, int]) -> None:
    clock = Clock()
    run = follower(clock, signs)
    assert run.wait(0.0).state is Execution.RUNNING and not run.ended
    play(run, clock, signs)
    assert run.ended
    verdict = run.wait(0.0)
    assert verdict.state is Execution.ARRIVED and verdict.progress == 1.0
    assert run.stopped is None


def test_an_arm_that_does_not_move_fails_with_the_monitors_reason() -> None:
    clock = Clock()
    run = follower(clock)
    run.on_joint_state(state(TRAJECTORY.q[0], [0.0, 0.0]), clock.now + 0.05)
    clock.now += 0.6
    verdict = run.wait(0.0)  # the deadline is checked on a wake-up without any state
    assert verdict.state is Execution.FAILED
    assert 'did not start moving within 0.5 s' in verdict.reason and run.ended


def test_a_state_without_our_joints_only_advances_the_clock() -> None:
    clock = Clock()
    run = follower(clock)
    clock.now += 0.6
    run.on_joint_state(conversions.joint_state(['wrist'], [0.0]), clock.now)
    assert run.ended and 'no joint_states received' in run.wait(0.0).reason


def test_a_stopped_follower_wakes_its_waiter_and_keeps_the_first_reason() -> None:
    clock = Clock()
    run = follower(clock)
    woke = []
    waiter = threading.Thread(target=lambda: woke.append(run.wait(10.0)))
    waiter.start()
    started = time.monotonic()
    run.stop(Outcome.CANCELED, 'canceled by the client')
    run.stop(Outcome.PREEMPTED, 'later')
    waiter.join(5.0)
    assert woke and time.monotonic() - started < 5.0
    assert woke[0].state is Execution.RUNNING
    assert run.stopped == (Outcome.CANCELED, 'canceled by the client')


def test_a_new_trajectory_sent_ends_the_following_of_the_previous_one() -> None:
    clock = Clock()
    executions = Executions()
    first, second = follower(clock), follower(clock)
    executions.sent(1, 'plan_trajectory', first)
    assert executions.current is first
    executions.on_joint_state(state(TRAJECTORY.q[0], [0.0, 0.0]), clock.now)
    executions.sent(2, 'plan_trajectory', second)
    assert first.stopped == (Outcome.PREEMPTED,
                             'request 2 (plan_trajectory) sent a new trajectory to the arm')
    executions.sent(3, 'plan', None)  # a trajectory nobody follows
    assert second.stopped[0] is Outcome.PREEMPTED and 'request 3 (plan)' in second.stopped[1]
    assert executions.current is None
    third = follower(clock)
    executions.sent(4, 'plan_trajectory', third)
    executions.finish(first)  # not the current one: nothing changes
    assert executions.current is third
    executions.stop_all('the planner is shutting down')
    assert third.stopped == (Outcome.PREEMPTED, 'the planner is shutting down')
    assert executions.current is None


# --- a goal canceled or preempted while it executes: its stop ------------------------------


def test_a_newer_goal_waits_until_the_moving_goal_has_settled() -> None:
    still = GoalRun(None)
    started = time.monotonic()
    still.preempt('preempted by a newer goal (request 2)', 10.0)  # not moving: no wait
    assert time.monotonic() - started < 5.0
    assert still.interruption == (Outcome.PREEMPTED, 'preempted by a newer goal (request 2)')
    moving, clock = GoalRun(None), Clock()
    sent = follower(clock)
    assert moving.send(lambda: sent) is sent and moving.moving and not moving.halted.is_set()
    done = threading.Event()
    waiter = threading.Thread(target=lambda: (moving.preempt('newer', 10.0), done.set()))
    waiter.start()
    assert wait_stopped(sent) and not done.wait(0.3)  # stopped, and waiting for the halt
    moving.settled()
    assert done.wait(5.0) and not moving.moving
    waiter.join(5.0)


def wait_stopped(sent: ExecutionFollower) -> bool:
    wait_for(lambda: sent.stopped is not None, 5.0)
    return sent.stopped == (Outcome.PREEMPTED, 'newer')


def halting_graph(q: np.ndarray, qd: np.ndarray) -> SimpleNamespace:
    """Return a typed interface's stand-in: clock, logger, joint state, command publisher."""
    clock = SimpleNamespace(now=lambda: SimpleNamespace(nanoseconds=0))
    node = SimpleNamespace(get_clock=lambda: clock,
                           get_logger=lambda: SimpleNamespace(warning=lambda line: None))
    inputs = SimpleNamespace(snapshot=lambda: SimpleNamespace(joint_state=state(q, qd)))
    published: list[object] = []
    return SimpleNamespace(node=node, command=SimpleNamespace(publish=published.append),
                           path=SimpleNamespace(executions=Executions(), inputs=inputs),
                           published=published)


SETTINGS = SimpleNamespace(joint_names=NAMES, joint_signs=(1, 1), frame_id='base_link',
                           max_acceleration=[2.0, 2.0])


@pytest.mark.parametrize('replaced', [False, True], ids=['canceled', 'another_trajectory'])
def test_a_goal_interrupted_while_executing_stops_its_arm_along_its_path(replaced: bool) -> None:
    curve = ControllerCurve.build(TRAJECTORY, [1.0, 1.0])
    q, qd, _ = curve.sample(0.4 * TRAJECTORY.duration)
    graph, clock, run = halting_graph(q, qd), Clock(), GoalRun(None)
    sent = follower(clock)
    run.send(lambda: (graph.path.executions.sent(7, 'plan_trajectory', sent), sent)[1])
    if replaced:  # another request's trajectory replaces the playing one: no stop
        graph.path.executions.sent(8, 'plan', None)
    run.interrupt(Outcome.CANCELED, 'canceled by the client')
    note = halt(graph, run, SimpleNamespace(number=7, settings=SETTINGS), curve, 0, sent,
                Scene(np.zeros((0, 2))))
    assert run.halted.is_set() and not run.moving
    if replaced:
        assert note == '' and not graph.published and graph.path.executions.braking is None
        return
    assert note.startswith(': the arm was stopped along its path within the acceleration '
                           'limits (at rest in '), note
    [stop] = graph.published
    end = np.array(stop.points[-1].positions)
    assert list(stop.points[-1].velocities) == [0.0, 0.0]
    assert locate(curve, end, 0)[1] < 1e-3  # it rests on the path, further along
    assert np.all((end - q) * np.sign(qd) >= 0.0)
    np.testing.assert_allclose(graph.path.executions.braking.rest, end, atol=1e-12)


# --- the settings in force --------------------------------------------------------------------

def test_the_urdfs_arm_stays_on_top_of_later_parameter_changes() -> None:
    values = defaults(PLANNER_PARAMETERS)
    parameters = PlannerSettings.from_values(values)
    held = NodeSettings(parameters, values)
    assert held.settings is parameters and held.values == values
    arm = held.set_arm(parse_arm(other_arm_urdf(1.5, 1.0), 'base_link', 'tool0'))
    assert arm.arm.link_lengths.tolist() == [1.5, 1.0]
    assert arm.geometry_source.startswith('robot_description')
    changed = dict(values, clearance=0.1, link_lengths=[0.7, 0.7])
    settings, warning = held.set_parameters(PlannerSettings.from_values(changed), changed)
    assert warning == '' and held.settings is settings
    assert settings.clearance == 0.1 and settings.arm.link_lengths.tolist() == [1.5, 1.0]
    assert held.values['clearance'] == 0.1
