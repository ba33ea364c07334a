"""
What every node and tool of the ROS shell shares: QoS, parameters, the executor, processes.

:mod:`~trajga_ros.ros.support.node_support` (QoS, parameter declaration, ``main``),
:mod:`~trajga_ros.ros.support.parameter_spec` and :mod:`~trajga_ros.ros.support.parameters` (the
planner's parameters and their validation), :mod:`~trajga_ros.ros.support.executor` (the
multi-threaded executor) and :mod:`~trajga_ros.ros.support.processes` (node executables as child
processes, and the DDS isolation of every process this repository starts). Imports only
:mod:`trajga_ros.ros.dependencies` of the ROS shell.
"""
