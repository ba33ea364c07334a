"""
The ROS 2 shell around the numpy core: nodes, their parts, a client, the demo and the load.

Everything that imports rclpy or ROS messages is here; nothing outside this package imports
from it. The nodes: :mod:`~trajga_ros.ros.planner_node` (the thin shell that reads a
:mod:`~trajga_ros.ros.request`, has it planned by the :mod:`~trajga_ros.ros.worker` thread, one
:mod:`~trajga_ros.ros.job` at a time with its :mod:`~trajga_ros.ros.progress`, and sends the
result through :mod:`~trajga_ros.ros.publishers`, worded by :mod:`~trajga_ros.ros.status` and
drawn by :mod:`~trajga_ros.ros.markers`) and :mod:`~trajga_ros.ros.fake_arm_node` (which plays
trajectories with :mod:`~trajga_ros.ros.playback`). What both share:
:mod:`~trajga_ros.ros.parameters`, :mod:`~trajga_ros.ros.node_support`,
:mod:`~trajga_ros.ros.conversions` (every message conversion) and
:mod:`~trajga_ros.ros.executor`. Tools: :mod:`~trajga_ros.ros.client` (``trajga request``),
:mod:`~trajga_ros.ros.demo` (``trajga demo``), :mod:`~trajga_ros.ros.load` (``make load``, with
:mod:`~trajga_ros.ros.load_graph` and :mod:`~trajga_ros.ros.load_report`) and
:mod:`~trajga_ros.ros.processes` (node executables as child processes);
:mod:`~trajga_ros.ros.execution_monitor` judges from joint states whether an executed
trajectory arrived. The modules that need no ROS graph (conversions, playback, job, progress,
worker, status, markers, parameters, execution_monitor) are unit-tested without one.
"""
