"""
The ROS 2 shell around the numpy core: the planner and fake-arm nodes, the client, the demo.

Everything that imports rclpy or ROS messages is here; nothing outside this package imports
from it. Its subpackages, each importing only those listed before it (never a later one):

- :mod:`~trajga_ros.ros.support`: QoS, parameters, the executor, child processes;
- :mod:`~trajga_ros.ros.messages`: every message conversion (and CDR serialisation);
- :mod:`~trajga_ros.ros.fake_arm`: the fake arm node (playback in :mod:`trajga_ros.control`);
- :mod:`~trajga_ros.ros.client`: ``trajga request`` and ``trajga demo``;
- :mod:`~trajga_ros.ros.requests`: a request read from the inputs, its job and worker thread;
- :mod:`~trajga_ros.ros.execution`: following an execution, replanning, stopping;
- :mod:`~trajga_ros.ros.planner`: the planner node's shell, request path and outputs.

:mod:`~trajga_ros.ros.dependencies` (standard library only) checks the nodes' run-time
packages and holds the console-script launchers ``planner_node`` and ``fake_arm_node``. The
controller mathematics that needs no ROS is in :mod:`trajga_ros.control`; the load test of the
planner node in ``benchmarks/load``.
"""
