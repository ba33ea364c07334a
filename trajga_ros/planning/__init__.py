"""
The planning problem, the path model the GA searches, the planner and its result.

The names below are the package's public API; import them from here, not from its modules.
"""

from trajga_ros.planning.planner import (
    check_endpoint,
    EXECUTION_MARGIN,
    first_dense_feasible,
    PathModel,
    plan,
    PlanningProblem,
    PlanResult,
)

__all__ = ['check_endpoint', 'EXECUTION_MARGIN', 'first_dense_feasible', 'PathModel', 'plan',
           'PlanningProblem', 'PlanResult']
