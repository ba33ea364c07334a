"""
The paper's own task-space form for planar chains (issue 18, item 3): the tip's Hermite path.

Modules: :mod:`~trajga_ros.planning.task_space_chain.geometry` (the robot read as a planar
chain, closed-form inverse kinematics with the redundancy given),
:mod:`~trajga_ros.planning.task_space_chain.model` (the tip's Hermite path and the redundant
link angles as genes, the score), :mod:`~trajga_ros.planning.task_space_chain.search` (seeds and
the compass polish), :mod:`~trajga_ros.planning.task_space_chain.ends` (the verdict on the
request's ends), :mod:`~trajga_ros.planning.task_space_chain.planner` (:func:`plan`, the
joint-space planner's signature and outcomes) and
:mod:`~trajga_ros.planning.task_space_chain.both` (:func:`plan_both`: both forms on one request).
It talks to the arm only through :class:`trajga_ros.robot.Robot`.
"""

from trajga_ros.planning.task_space_chain.both import FORMS, plan_both, PlannedForms
from trajga_ros.planning.task_space_chain.geometry import PlanarChain
from trajga_ros.planning.task_space_chain.planner import (
    plan,
    TASK_SPACE_CONFIG,
    TASK_SPACE_SOURCES,
)

__all__ = ['FORMS', 'plan', 'plan_both', 'PlanarChain', 'PlannedForms', 'TASK_SPACE_CONFIG',
           'TASK_SPACE_SOURCES']
