"""
Conversion between ROS messages and the numpy core's arrays (SI units, radians).

:mod:`~trajga_ros.ros.messages.conversions` converts every message the nodes use;
:mod:`~trajga_ros.ros.messages.cdr` serialises the two large ones directly to CDR bytes, and
:mod:`~trajga_ros.ros.messages.cdr_check` checks those bytes against rclpy's serialisation.
Imports nothing of the ROS shell.
"""
