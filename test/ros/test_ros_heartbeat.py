"""
The /diagnostics heartbeat of the planner between requests, and the status names.

PlannerPublishers is tested on a bare node (its quiet rules with an injected clock, its timer
spun), then inside a planner node: heartbeats before the first request, none while a plan
reports its progress, the last outcome after it.
"""

from __future__ import annotations

import math
import threading
import time
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
import numpy as np
import pytest
from rclpy.node import Node
from support.ros_graph import RosGraph
from support.ros_results import fake_result
from support.waiting import wait_for
from trajga_ros.core.outcome import Outcome
from trajga_ros.ros.planner.publishers import HEARTBEAT_PERIOD, PlannerPublishers
from trajga_ros.ros.requests.progress import Progress
from trajga_ros.ros.requests.request import Request
from trajga_ros.ros.support.parameters import defaults, PLANNER_PARAMETERS, PlannerSettings

pytestmark = pytest.mark.timeout(120)

SETTINGS = PlannerSettings.from_values(defaults(PLANNER_PARAMETERS))
#: The generations of a request with the default parameters (the default preset's).
GENERATIONS = SETTINGS.ga.generations
START, TARGET, OBSTACLE = (1.7, 0.8), (-1.8, 0.2), (-0.2, 1.5)


class Clock:
    """A monotonic clock the test moves by hand (s)."""

    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


class Listener(Node):
    """Record every status on /diagnostics with the time it arrived (monotonic, s)."""

    def __init__(self, context: Any) -> None:
        super().__init__('diagnostics_listener', context=context)
        self.lock = threading.Lock()
        self.received: list[tuple[float, DiagnosticStatus]] = []
        self.create_subscription(DiagnosticArray, '/diagnostics', self._record, 100)

    def _record(self, msg: DiagnosticArray) -> None:
        with self.lock:
            self.received.extend((time.monotonic(), status) for status in msg.status)

    def statuses(self, name: str,
                 state: str | None = None) -> list[tuple[float, DiagnosticStatus]]:
        with self.lock:
            received = list(self.received)
        return [(t, s) for t, s in received if s.name == name
                and (state is None or values_of(s).get('state') == state)]


def values_of(status: DiagnosticStatus) -> dict[str, str]:
    return {kv.key: kv.value for kv in status.values}


class SettingsNode(Node):
    """A node with the planner's ``settings``, as PlannerPublishers reads them."""

    settings = SETTINGS


def a_request(number: int) -> Request:
    return Request(number, 'plan', SETTINGS, start=np.array(START), target=np.array(TARGET),
                   obstacles=np.zeros((0, 2)))


def test_the_heartbeat_is_quiet_while_a_request_runs_and_after_any_status(
        ros_graph: RosGraph) -> None:
    clock = Clock()
    busy = threading.Event()
    node = SettingsNode('planner_like', namespace='/arm7', context=ros_graph.context)
    publishers = PlannerPublishers(node, busy=busy.is_set, clock=clock)
    node.destroy_timer(publishers.heartbeat_timer)  # driven by hand here
    listener = ros_graph.add(Listener(ros_graph.context))
    name = '/arm7/planner_like: planning'
    try:
        assert wait_for(lambda: node.count_subscribers('/diagnostics') >= 1)
        assert publishers.publish_heartbeat()  # nothing was sent yet
        assert not publishers.publish_heartbeat()  # a status was sent just now
        clock.now += HEARTBEAT_PERIOD
        assert publishers.publish_heartbeat()
        # A request reports progress: quiet until its outcome, however long it plans.
        publishers.publish_progress(a_request(3), Progress(1, math.inf, False, 0.1))
        clock.now += 10 * HEARTBEAT_PERIOD
        assert not publishers.publish_heartbeat()
        publishers.publish_result(a_request(3), fake_result(Outcome.GOAL_IN_COLLISION,
                                                            'the goal is in collision'))
        assert not publishers.publish_heartbeat()  # the outcome was just sent
        clock.now += HEARTBEAT_PERIOD
        busy.set()  # the node says it works on something (an execution)
        assert not publishers.publish_heartbeat()
        busy.clear()
        assert publishers.publish_heartbeat()
        # A late progress report of an answered request does not silence it for good.
        publishers.publish_progress(a_request(3), Progress(2, math.inf, False, 0.2))
        clock.now += HEARTBEAT_PERIOD
        assert publishers.publish_heartbeat()
        assert wait_for(lambda: len(listener.statuses(name)) == 7)
        kinds = [(values_of(s)['state'], s.message) for _, s in listener.statuses(name)]
        idle_after = ('idle', 'idle, last request 3: GOAL_IN_COLLISION')
        assert kinds == [('idle', 'idle, no request yet'), ('idle', 'idle, no request yet'),
                         ('planning', f'planning, generation 1/{GENERATIONS}, no feasible path '
                                      f'yet, 0.10 s'),
                         ('done', kinds[3][1]), idle_after,
                         ('planning', f'planning, generation 2/{GENERATIONS}, no feasible path '
                                      f'yet, 0.20 s'),
                         idle_after]
        assert kinds[3][1].startswith('GOAL_IN_COLLISION')
        _, last = listener.statuses(name, 'idle')[-1]
        assert last.level == DiagnosticStatus.OK and last.hardware_id == '/arm7/planner_like'
        assert values_of(last) == {'state': 'idle', 'last_request': '3',
                                   'last_outcome': 'GOAL_IN_COLLISION',
                                   'geometry_source': 'parameters'}
    finally:
        node.destroy_node()


def test_the_heartbeat_timer_beats_about_once_a_second(ros_graph: RosGraph) -> None:
    node = ros_graph.add(SettingsNode('planner_like', context=ros_graph.context))
    PlannerPublishers(node)
    listener = ros_graph.add(Listener(ros_graph.context))
    name = '/planner_like: planning'
    # Liveness: three beats come, within a generous bound.
    assert wait_for(lambda: len(listener.statuses(name, 'idle')) >= 3, timeout=20.0)
    times = [t for t, _ in listener.statuses(name, 'idle')]
    # Never faster than the period (the quiet rule), whatever the load.
    assert min(np.diff(times)) > 0.8 * HEARTBEAT_PERIOD
    _, beat = listener.statuses(name, 'idle')[0]
    assert beat.message == 'idle, no request yet' and beat.level == DiagnosticStatus.OK


def test_a_planner_beats_between_requests_and_not_while_it_plans(ros_graph: RosGraph) -> None:
    # The paper's GA (120 individuals, no early stop) with no end but its 1 s budget: a second
    # of progress statuses.
    ros_graph.planner(seed=1, preset='paper', generations=10**7, max_planning_time=1.0)
    listener = ros_graph.add(Listener(ros_graph.context))
    client = ros_graph.client()
    name = '/trajga_planner: planning'
    assert wait_for(lambda: listener.statuses(name, 'idle'), timeout=20.0), \
        'no heartbeat before the first request'
    _, first = listener.statuses(name, 'idle')[0]
    assert first.message == 'idle, no request yet'
    assert values_of(first)['geometry_source'] == 'parameters'
    assert first.hardware_id == '/trajga_planner'
    client.set_obstacles([OBSTACLE])
    _, outcome = client.plan(TARGET, start=START)
    # Whatever the GA found: the heartbeat reports the outcome.
    request, name_of_outcome = outcome['request'], outcome['outcome']
    after = f'idle, last request {request}: {name_of_outcome}'
    assert wait_for(lambda: [s for _, s in listener.statuses(name, 'idle')
                             if s.message == after], timeout=20.0)
    with listener.lock:
        received = [s for _, s in listener.received if s.name == name]
    states = [values_of(s)['state'] for s in received]
    first_progress, done = states.index('planning'), states.index('done')
    assert states.count('planning') >= 2
    assert 'idle' not in states[first_progress:done]  # quiet while it plans
    assert states[done + 1:] and set(states[done + 1:]) == {'idle'}
    assert values_of(received[-1])['last_outcome'] == name_of_outcome
