"""
Conversion between ROS messages and the numpy core's arrays (SI units, radians).

:mod:`~trajga_ros.ros.messages.conversions` converts every message the nodes use,
:mod:`~trajga_ros.ros.messages.scene` the scene's (collision objects, point clouds) and
:mod:`~trajga_ros.ros.messages.cloud_cdr` reads a point cloud from its CDR bytes in place;
:mod:`~trajga_ros.ros.messages.cdr` serialises the trajectory and the path directly to CDR, and
:mod:`~trajga_ros.ros.messages.cdr_check` checks those bytes against rclpy's serialisation.
Imports nothing of the ROS shell.
"""
