"""
Following a planned trajectory's execution from joint states, and replanning when it is blocked.

:mod:`~trajga_ros.ros.execution.execution` follows one execution (the verdicts come from
:mod:`trajga_ros.control.execution_monitor`), :mod:`~trajga_ros.ros.execution.replan` replans
when an obstacle blocks the rest of the path, :mod:`~trajga_ros.ros.execution.replan_stop` stops
the arm when it must. The mathematics (controller curves, brakes) is in :mod:`trajga_ros.control`;
imports :mod:`trajga_ros.ros.requests`, :mod:`trajga_ros.ros.messages` and
:mod:`trajga_ros.ros.support`.
"""
