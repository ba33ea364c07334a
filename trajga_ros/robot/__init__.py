"""
The robot seam: what the planning layer may ask of an arm (:class:`Robot`).

Implementations: the paper's planar two-link arm (``trajga_ros.robot.two_link``) and serial
chains read from a URDF (``trajga_ros.robot.chain``). The planning layer imports this package,
never an implementation's internals.
"""

from trajga_ros.robot.obstacles import Obstacles
from trajga_ros.robot.protocol import InverseResult, PoseGoal, Robot

__all__ = ['InverseResult', 'Obstacles', 'PoseGoal', 'Robot']
