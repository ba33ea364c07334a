"""Plan results as a fake planner returns them, for the tests of the ROS layer."""

from __future__ import annotations

from typing import Any

from trajga_ros.core.outcome import Outcome
from trajga_ros.ga import GAResult
from trajga_ros.planning import PlanResult


def fake_result(outcome: Outcome, reason: str = '', *, generations: int = 0,
                evaluations: int = 0, **fields: Any) -> PlanResult:
    """
    Build a result as if the GA had run ``generations`` generations.

    :param fields: other :class:`PlanResult` fields (``reason``, ``cost``, ``plan_time_s``...).
    """
    return PlanResult(outcome, reason,
                      ga=GAResult(generations=generations, evaluations=evaluations), **fields)
