"""What the replanning tests share: the goal they send and the arm's states they check."""

from __future__ import annotations

from typing import Any

import numpy as np
from trajga_interfaces.action import PlanTrajectory

from support.typed_goals import ready_client, typed_request

#: The fake arm's start_tolerance (rad) in the replanning tests. The in-process arm shares the
#: test's executor: on a busy machine it has taken a stop trajectory 0.3 s after the planner
#: sent it (5 ms after the news), when the stop's point for that moment was 0.058 rad off the
#: arm's state, and refused it under the default 0.01 rad; these tests judge the planner's stops,
#: not the test process's scheduling.
STOP_START_TOLERANCE = 0.2

#: The paper's one-obstacle case: the goal every replanning test sends, and its obstacle.
TARGET, OBSTACLE = (-1.8, 0.2), (-0.2, 1.5)


def replanning_goal(**fields: Any) -> PlanTrajectory.Goal:
    """Build a goal to TARGET from the arm's state, executed with ``replan`` (fields override)."""
    fields = {'execute': True, 'replan': True, **fields}
    return typed_request(PlanTrajectory.Goal, TARGET, **fields)


def states_since(client: Any, since: float) -> np.ndarray:
    """Return the joint positions the client received since ``since`` (monotonic s), (n, dof)."""
    with client.lock:
        return np.array([msg.position for t, msg in client.joint_states if t >= since])


def start_goal(ros_graph: Any, planner: dict[str, Any], **fields: Any) -> tuple[Any, ...]:
    """
    Start a planner (``planner``: its parameters) and a fake arm, and send a replanning goal.

    :param fields: the goal's fields (see :func:`replanning_goal`).
    :return: ``(planner node, fake arm, test client, goal record)``; the client knows the
        paper's obstacle and sees the arm's joint states.
    """
    node = ros_graph.planner(**planner)
    arm = ros_graph.fake_arm(publish_rate=100.0, start_tolerance=STOP_START_TOLERANCE)
    client = ready_client(ros_graph, [OBSTACLE])
    return node, arm, client, client.send_goal(replanning_goal(**fields))
