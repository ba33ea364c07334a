"""
Replanning more than once in one goal, in one process: two obstacles, one after the other.

The planner and the fake arm run in-process, the fake arm in real time. A first obstacle on the
rest of the plan makes the goal stop and replan; once the arm executes the new plan, a second
obstacle appears on the rest of that one (each halfway from the arm to the end). With
``max_replans`` 5 the goal replans again and arrives (``replans`` 2); with ``max_replans`` 1
the arm stops and the goal ends NO_VALID_PATH.
The judge of safety is the independent checker over every joint state the client heard after
each obstacle was published. Every bound on time is a liveness bound.
"""

from __future__ import annotations

import time

from action_msgs.msg import GoalStatus
import numpy as np
import pytest
from support.replanning import (
    OBSTACLE,
    replanning_goal,
    start_goal,
    states_since,
    STOP_START_TOLERANCE,
    TARGET,
)
from support.ros_checks import independent_violations
from support.ros_graph import RosGraph
from support.typed_goals import ready_client
from support.waiting import wait_for
from trajga_ros.robot.two_link.kinematics import TwoLinkArm
from trajga_ros.ros.messages import conversions

pytestmark = pytest.mark.timeout(120)

ARM = TwoLinkArm()
CLEARANCE = 0.02                                           # config/planner.yaml
Q_TARGET = ARM.inverse(np.array(TARGET))
PLANNER = {'seed': 1, 'max_planning_time': 10.0}


def executing_after(record: object, replans: int, progress: float) -> None:
    """Wait until the goal executes its plan after ``replans`` replans, ``progress`` along."""
    def seen() -> bool:
        states = [(f.state, f.progress) for f in record.feedbacks()]
        starts = [i for i in range(1, len(states))
                  if states[i][0] == 'EXECUTING' and states[i - 1][0] != 'EXECUTING']
        return len(starts) > replans and any(
            state == 'EXECUTING' and done >= progress for state, done in states[starts[replans]:])
    assert wait_for(seen, 30.0), [f.state for f in record.feedbacks()]


def block(client: object, plan: np.ndarray, obstacles: list) -> tuple[list, float]:
    """
    Publish an obstacle on the rest of ``plan``; return all the obstacles, and when.

    It is where the tip will be halfway from the arm (its latest state) to the plan's end: far
    enough ahead for the stop, which goes on along the path while it brakes.
    """
    now = int(np.argmin(np.linalg.norm(plan - client.latest_state().position, axis=1)))
    new = tuple(ARM.forward(plan[now + (len(plan) - now) // 2]))
    assert independent_violations(plan[now:], [new], CLEARANCE) != (0, 0)
    obstacles = [*obstacles, new]
    published = time.monotonic()
    client.obstacles_publisher.publish(conversions.points_to_pose_array(obstacles,
                                                                        'base_link'))
    return obstacles, published


def sent_plan(client: object, index: int) -> np.ndarray:
    assert wait_for(lambda: len(client.trajectories) > index), 'no such trajectory'
    return np.array([p.positions for p in client.trajectories[index].points])


def two_obstacles_one_after_the_other(client: object, record: object) -> tuple[list, float]:
    """Block the plan (at a quarter of it), then the replan (at a tenth of it)."""
    executing_after(record, 0, 0.25)
    obstacles, published = block(client, sent_plan(client, 0), [OBSTACLE])
    executing_after(record, 1, 0.1)  # the stop (trajectory 1), then the replan (2)
    obstacles, _ = block(client, sent_plan(client, 2), obstacles)
    return obstacles, published


def test_two_obstacles_one_after_the_other_make_two_replans_and_the_arm_arrives(
        ros_graph: RosGraph) -> None:
    planner, arm, client, record = start_goal(ros_graph, PLANNER)
    obstacles, published = two_obstacles_one_after_the_other(client, record)
    status, result = record.result(60.0)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.outcome
    assert result.executed and result.replans == 2
    assert np.max(np.abs(arm.state.q - Q_TARGET)) <= planner.settings.goal_tolerance
    # Plan, stop, replan, stop, replan; all taken up by the arm.
    assert len(client.trajectories) == 5 and arm.rejected_count == 0
    kinds = [event.kind for event in planner.replan_events]
    assert kinds == ['obstacles', 'obstacles']
    assert all(event.safe and event.outcome == 'SUCCEEDED' for event in planner.replan_events)
    states = states_since(client, published)
    assert len(states) > 100
    assert independent_violations(states, obstacles, CLEARANCE) == (0, 0)
    # The result is the plan executed last, from where the second stop ended.
    q = np.array([p.positions for p in result.trajectory.points])
    assert np.max(np.abs(q[0] - planner.replan_events[-1].stop)) <= 1e-9
    assert independent_violations(q, obstacles, CLEARANCE) == (0, 0)


def test_a_second_block_with_max_replans_used_up_stops_the_arm_no_valid_path(
        ros_graph: RosGraph) -> None:
    planner = ros_graph.planner(**PLANNER, max_replans=1)
    arm = ros_graph.fake_arm(publish_rate=100.0, start_tolerance=STOP_START_TOLERANCE)
    client = ready_client(ros_graph, [OBSTACLE])
    record = client.send_goal(replanning_goal())
    obstacles, published = two_obstacles_one_after_the_other(client, record)
    status, result = record.result(60.0)
    assert status == GoalStatus.STATUS_ABORTED
    assert result.outcome.name == 'NO_VALID_PATH', result.outcome
    assert 'the arm stopped and max_replans (1) replans were made already' in \
        result.outcome.reason
    assert result.replans == 1 and not result.executed
    # At rest where the second stop ends (the goal ends once the arm is within goal_tolerance
    # of it, at rest; the stop's last millimetres may still play), nothing more sent.
    assert wait_for(lambda: not arm.playing, 5.0)
    assert np.max(np.abs(arm.state.q - planner.replan_events[-1].stop)) <= \
        planner.settings.goal_tolerance
    client.next_states(25)  # a trajectory sent before these states would have arrived
    assert len(client.trajectories) == 4 and arm.rejected_count == 0  # plan, stop, replan, stop
    assert independent_violations(states_since(client, published), obstacles,
                                  CLEARANCE) == (0, 0)
