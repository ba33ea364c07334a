"""
The planner for serial chains in joint space (issue 18): the paper's GA over Hermite paths.

Modules: :mod:`~trajga_ros.planning.joint_space.problem` (the request),
:mod:`~trajga_ros.planning.joint_space.ends` (the verdict on its ends, inverse kinematics),
:mod:`~trajga_ros.planning.joint_space.model` (the Hermite path model and its score),
:mod:`~trajga_ros.planning.joint_space.seeds` (seeds and the compass polish),
:mod:`~trajga_ros.planning.joint_space.connect` (the RRT-Connect fallback and shortcuts),
:mod:`~trajga_ros.planning.joint_space.budget` (the time budget kept on every phase),
:mod:`~trajga_ros.planning.joint_space.report` (the result of a path found),
:mod:`~trajga_ros.planning.joint_space.planner` (:func:`plan`). It talks to the arm only through
:class:`trajga_ros.robot.Robot`.
"""

from trajga_ros.planning.joint_space.planner import JOINT_SPACE_CONFIG, JOINT_SPACE_SOURCES, plan
from trajga_ros.planning.joint_space.problem import JointSpaceProblem

__all__ = ['JOINT_SPACE_CONFIG', 'JOINT_SPACE_SOURCES', 'JointSpaceProblem', 'plan']
