"""
The ROS 2 shell around the numpy core: message conversions, nodes, a client and the demo.

Everything here imports rclpy or ROS messages; nothing in the core imports from here. The
modules that need no ROS graph (:mod:`conversions`, :mod:`playback`, :mod:`plan_worker`,
:mod:`planner_parameters`) are unit-tested without one.
"""
