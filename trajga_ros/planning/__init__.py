"""
The planning problem, the path model the GA searches, the planner and its result.

Modules: :mod:`~trajga_ros.planning.problem` (the request and its options, the endpoint
check), :mod:`~trajga_ros.planning.model` (what a candidate means, its score),
:mod:`~trajga_ros.planning.planner` (:func:`plan`), :mod:`~trajga_ros.planning.result`
(:class:`PlanResult`), :mod:`~trajga_ros.planning.analysis` (what the figures show).
The names below are the package's public API; import them from here, not from its modules.
"""

from trajga_ros.planning.model import PathModel
from trajga_ros.planning.planner import first_dense_feasible, plan
from trajga_ros.planning.problem import check_endpoint, EXECUTION_MARGIN, PlanningProblem
from trajga_ros.planning.result import PlanResult

__all__ = ['check_endpoint', 'EXECUTION_MARGIN', 'first_dense_feasible', 'PathModel', 'plan',
           'PlanningProblem', 'PlanResult']
