"""
Tests of compute_trajectory and of the typed codes every entry point gives a bad request.

The service plans only; its request is the action's goal without ``execute``. The typed codes
of the reliability matrix (NaN pose, unreachable goal, goal in collision, unknown preset,
negative budget, stale joint state) are checked through the service (and the stale state
through all four entry points); the message helpers are checked without a graph.
"""

from __future__ import annotations

import math
import time
from typing import Any

from action_msgs.msg import GoalStatus
from geometry_msgs.msg import Point
import numpy as np
from numpy.testing import assert_allclose
import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from support.ros_graph import check_trajectory_is_acceptable, RosGraph, TestClient
from support.typed_goals import ready_client, typed_request
from support.waiting import wait_for
from trajga_interfaces.action import PlanTrajectory
from trajga_interfaces.msg import PlanOutcome
from trajga_interfaces.srv import ComputeTrajectory
from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import PRESETS
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.ros.messages import conversions
from trajga_ros.ros.requests.request import RequestRefused
from trajga_ros.ros.requests.typed_messages import outcome_msg, points_xy, request_config
from trajga_ros.ros.support.parameters import defaults, PLANNER_PARAMETERS, PlannerSettings

pytestmark = pytest.mark.timeout(90)

START, TARGET, OBSTACLE = (1.7, 0.8), (-1.8, 0.2), (-0.2, 1.5)
NAMES = ['joint1', 'joint2']
ARM = TwoLinkArm()
Q0 = np.array([0.08996508463129005, 0.6997549963688924])  # config/fake_arm.yaml: START
QUICK = {'seed': 1, 'generations': 30}


def compute(target: Any = TARGET, **fields: Any) -> ComputeTrajectory.Request:
    return typed_request(ComputeTrajectory.Request, target, **fields)


def check_outcome(response: Any, name: str, words: str = '') -> None:
    """Check the outcome's code, name and reason, and that a failure carries no plan."""
    outcome = response.outcome
    assert outcome.name == name, outcome
    assert outcome.code == getattr(PlanOutcome, name)
    assert words in outcome.reason, outcome.reason
    assert (outcome.reason == '') == (name == 'SUCCEEDED'), outcome
    if name != 'SUCCEEDED':
        assert not response.trajectory.points and not response.path.poses


def test_compute_trajectory_returns_the_plan_without_sending_it(ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    arm = ros_graph.fake_arm(time_scale=10.0, publish_rate=100.0)
    client = ready_client(ros_graph, [OBSTACLE])
    response = client.compute(compute())
    check_outcome(response, 'SUCCEEDED')
    check_trajectory_is_acceptable(response.trajectory, Q0)
    assert_allclose(conversions.path_to_points(response.path)[[0, -1]], [START, TARGET],
                    atol=1e-6)
    assert math.isfinite(response.cost) and response.generations >= 1
    assert response.planning_time > 0.0 and response.request_id >= 1
    client.next_states(25)  # a trajectory sent before these states would have arrived
    assert not client.trajectories and not client.paths  # nothing sent, nothing latched
    assert arm.accepted_count == 0 and not arm.playing
    # Equal seeds, equal plans: the same request again gives the same trajectory.
    again = client.compute(compute())
    assert again.request_id == response.request_id + 1
    assert [p.positions for p in again.trajectory.points] \
        == [p.positions for p in response.trajectory.points]


def test_bad_requests_get_their_typed_code_and_the_node_goes_on(ros_graph: RosGraph) -> None:
    ros_graph.planner(**QUICK)
    client = ros_graph.client()
    client.set_obstacles([OBSTACLE])
    nan_goal = compute(start=START)
    nan_goal.goal.pose.position.x = math.nan
    cases = [
        ('nan_goal', nan_goal, 'INVALID_INPUT', 'goal has a non-finite value'),
        ('nan_start', compute(start=(math.nan, 0.8)), 'INVALID_INPUT',
         'start has a non-finite value'),
        ('goal_in_another_frame', compute(start=START, frame_id='map'), 'INVALID_INPUT',
         "goal is in frame 'map'"),
        ('nan_obstacle', compute(start=START, obstacles=[(0.0, math.nan)]), 'INVALID_INPUT',
         'goal obstacles: obstacle 0 has a non-finite value'),
        ('unknown_preset', compute(start=START, preset='fast'), 'INVALID_INPUT',
         "unknown preset 'fast'"),
        ('negative_budget', compute(start=START, max_planning_time=-1.0), 'INVALID_INPUT',
         'max_planning_time must be a finite number'),
        ('nan_budget', compute(start=START, max_planning_time=math.nan), 'INVALID_INPUT',
         'got nan'),
        ('goal_beyond_the_reach', compute((3.0, 0.0), start=START), 'GOAL_UNREACHABLE',
         'outside the reachable annulus'),
        ('start_beyond_the_reach', compute(start=(0.0, -2.5)), 'START_UNREACHABLE', ''),
        ('goal_in_collision', compute(start=START, obstacles=[TARGET]), 'GOAL_IN_COLLISION',
         'within the clearance'),
        ('start_in_collision', compute(start=START, obstacles=[ARM.joint_positions(Q0)[1] / 2]),
         'START_IN_COLLISION', 'within the clearance'),
        # The request's obstacle and the topic's together block link 1 at theta1 = pi / 2.
        ('blocked_by_both_lists', compute(start=START, obstacles=[(0.0, 0.5)]),
         'NO_VALID_PATH', 'no collision-free path found in 30 generations'),
        ('no_joint_states', compute(), 'START_STATE_STALE',
         'use_current_state is true and no joint_states message has been received'),
    ]
    ids = []
    for name, request, outcome, words in cases:
        response = client.compute(request)
        check_outcome(response, outcome, words)
        ids.append(response.request_id)
    assert ids == sorted(set(ids))  # distinct, increasing
    # Only the request's obstacles: the topic's (here, on the target) are ignored.
    client.set_obstacles([TARGET])
    check_outcome(client.compute(compute(start=START)), 'GOAL_IN_COLLISION')
    response = client.compute(compute(start=START, ignore_obstacles_topic=True,
                                      obstacles=[OBSTACLE]))
    check_outcome(response, 'SUCCEEDED')
    assert response.request_id > ids[-1]


def test_a_request_has_its_own_preset_and_budget(ros_graph: RosGraph) -> None:
    # No generations parameter: each preset's own number of generations applies.
    ros_graph.planner(seed=1, stagnation_generations=0, max_planning_time=30.0)
    client = ros_graph.client()
    client.set_obstacles([OBSTACLE])
    paper = client.compute(compute(start=START, preset='paper'))
    check_outcome(paper, 'SUCCEEDED')
    assert paper.generations == PRESETS['paper'].generations == 500
    default = client.compute(compute(start=START))
    check_outcome(default, 'SUCCEEDED')
    assert default.generations == PRESETS['default'].generations
    # A budget of its own cuts the paper's GA short (it had a path long before).
    asked = time.monotonic()
    short = client.compute(compute(start=START, preset='paper', max_planning_time=0.005))
    check_outcome(short, 'SUCCEEDED')
    assert short.generations < 500 and time.monotonic() - asked < 10.0


def publish_joint_state(client: TestClient, q: Any) -> Any:
    """Publish a joint state a few times (the planner subscribes best effort)."""
    publisher = client.create_publisher(JointState, 'joint_states', 10)
    client.publish(publisher, conversions.joint_state(NAMES, q))  # stored when it returns
    return publisher


def test_a_stale_joint_state_is_refused_on_every_entry_point(ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(**QUICK, max_joint_state_age=0.3)
    client = ros_graph.client()
    publisher = publish_joint_state(client, Q0)
    client.publish(client.target_publisher, conversions.pose_stamped(TARGET, 'base_link'))
    assert wait_for(lambda: planner._path.inputs.snapshot().joint_state_age > 0.3)  # stale

    def stale(reason: str) -> bool:
        return 'longer than max_joint_state_age 0.3 s' in reason and ' s ago' in reason

    _, status = client.plan(TARGET)
    assert status['outcome'] == 'START_STATE_STALE' and stale(status['reason']), status
    response = client.call(client.latest_client, Trigger.Request())
    assert response.message.startswith('START_STATE_STALE: ') and stale(response.message)
    response = client.compute(compute())
    check_outcome(response, 'START_STATE_STALE')
    assert stale(response.outcome.reason)
    age = float(response.outcome.reason.split('received ')[1].split(' s ago')[0])
    assert age > 0.3
    status, result = client.send_goal(typed_request(PlanTrajectory.Goal, TARGET)).result()
    assert status == GoalStatus.STATUS_ABORTED
    assert result.outcome.name == 'START_STATE_STALE' and stale(result.outcome.reason)
    # A fresh state is planned from; a given start never looks at joint_states.
    client.publish(publisher, conversions.joint_state(NAMES, Q0))
    check_outcome(client.compute(compute()), 'SUCCEEDED')
    assert wait_for(lambda: planner._path.inputs.snapshot().joint_state_age > 0.3)  # stale
    check_outcome(client.compute(compute(start=START)), 'SUCCEEDED')
    # 0 turns the check off.
    assert planner.set_parameters([Parameter('max_joint_state_age', value=0.0)])[0].successful
    check_outcome(client.compute(compute()), 'SUCCEEDED')


# --- the messages, without a graph --------------------------------------------------------------

@pytest.mark.parametrize('outcome', list(Outcome), ids=[o.name for o in Outcome])
def test_every_outcome_has_its_plan_outcome_constant(outcome: Outcome) -> None:
    msg = outcome_msg(outcome, 'why')
    assert msg.name == outcome.name and msg.reason == 'why'
    assert msg.code == getattr(PlanOutcome, outcome.name)
    assert (msg.code > 0) == (outcome is Outcome.SUCCEEDED)


def test_a_requests_own_preset_and_budget_keep_the_ga_parameters() -> None:
    values = dict(defaults(PLANNER_PARAMETERS), generations=77, seed=5)
    settings = PlannerSettings.from_values(values)
    assert request_config(settings, values, '', 0.0) is None
    config = request_config(settings, values, 'paper', 0.0)
    assert config.population_size == PRESETS['paper'].population_size
    assert config.generations == 77 and config.seed == 5  # the parameters stay on top
    assert config.max_planning_time == settings.max_planning_time
    assert request_config(settings, values, ' ', 2.5).max_planning_time == 2.5
    for preset, budget, words in (('fast', 0.0, "unknown preset 'fast'"),
                                  ('', -0.1, 'got -0.1'), ('', math.inf, 'got inf')):
        with pytest.raises(RequestRefused, match=words) as refused:
            request_config(settings, values, preset, budget)
        assert refused.value.outcome is Outcome.INVALID_INPUT


def test_goal_obstacles_are_read_as_planar_points() -> None:
    points = points_xy([Point(x=1.0, y=2.0, z=3.0), Point(x=-0.5, y=0.0)])
    assert_allclose(points, [[1.0, 2.0], [-0.5, 0.0]])
    assert points_xy([]).shape == (0, 2)
    with pytest.raises(RequestRefused, match='obstacle 1 has a non-finite'):
        points_xy([Point(), Point(z=math.inf)])
