"""
Controller mathematics without ROS: how a joint_trajectory_controller plays a trajectory.

:mod:`~trajga_ros.control.playback` samples a trajectory as the controller does (linear, cubic
or quintic between points); :mod:`~trajga_ros.control.replan_curve` samples the controller's
curve densely and checks the rest of it against obstacles; :mod:`~trajga_ros.control.replan_brake`
builds the trajectories that stop the arm; :mod:`~trajga_ros.control.execution_monitor` judges
from joint states whether an execution arrived. Imports only :mod:`trajga_ros.core`; no rclpy,
no message package.
"""
