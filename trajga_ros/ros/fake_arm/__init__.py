"""
The fake arm node: plays joint trajectories as joint_trajectory_controller would.

:mod:`~trajga_ros.ros.fake_arm.fake_arm_node` (the node and its ``main``) samples trajectories
with :mod:`trajga_ros.control.playback`; :mod:`~trajga_ros.ros.fake_arm.fake_arm_parameters`
declares and checks its parameters. Imports :mod:`trajga_ros.ros.messages` and
:mod:`trajga_ros.ros.support` of the ROS shell.
"""
