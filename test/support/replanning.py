"""What the replanning tests share: the goal they send and the arm's states they check."""

from __future__ import annotations

from typing import Any

import numpy as np
from trajga_interfaces.action import PlanTrajectory

from support.typed_goals import typed_request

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
