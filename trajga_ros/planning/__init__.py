"""
The planning problem, the path model the GA searches, the planner and its result.

Modules: :mod:`~trajga_ros.planning.problem` (the request and its options, the endpoint
check), :mod:`~trajga_ros.planning.model` (what a candidate means, its score),
:mod:`~trajga_ros.planning.planner` (:func:`plan`), :mod:`~trajga_ros.planning.attempt` (one
pair of start and target configurations: seeds, GA, refinement, the straight joint motion),
:mod:`~trajga_ros.planning.refine` (the local polish), :mod:`~trajga_ros.planning.joint_paths`
(straight and grid paths made reportable), :mod:`~trajga_ros.planning.cspace` (the certified
joint-space grid search), :mod:`~trajga_ros.planning.proof` (the proof that no path exists),
:mod:`~trajga_ros.planning.fallback` (both, at growing resolutions, when the GA finds nothing),
:mod:`~trajga_ros.planning.result` (:class:`PlanResult`), :mod:`~trajga_ros.planning.analysis`
(what the figures show), :mod:`~trajga_ros.planning.warm` (the kernels' warm-up). The names
below are the package's public API; import them from here, not from its modules.

**Two joints.** Everything here but :mod:`~trajga_ros.planning.result` is the paper's
task-space planner for the planar two-link arm (:mod:`trajga_ros.robot.two_link`): a Hermite
path of the end effector in the plane, its analytic inverse kinematics, the exact segment
certificate and the two-dimensional joint-space grid. Each of those modules says so in its
docstring. :class:`PlanResult`, the time parameterisation (:mod:`trajga_ros.core.timing`), the
objective (:mod:`trajga_ros.core.objective`) and the GA hold for any number of joints; a planner
for other arms talks to them through :class:`trajga_ros.robot.Robot`.
"""

from trajga_ros.planning.model import PathModel
from trajga_ros.planning.planner import first_dense_feasible, plan
from trajga_ros.planning.problem import check_endpoint, end_configurations, PlanningProblem
from trajga_ros.planning.result import PATH_SOURCES, PlanResult

__all__ = ['check_endpoint', 'end_configurations', 'first_dense_feasible', 'PATH_SOURCES',
           'PathModel', 'plan', 'PlanningProblem', 'PlanResult']
