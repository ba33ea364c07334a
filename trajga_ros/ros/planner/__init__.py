"""
The planner node: its shell, the request path from a call to a reply, and what it publishes.

:mod:`~trajga_ros.ros.planner.planner_node` (the node and its ``main``) wires the
:mod:`~trajga_ros.ros.planner.request_path` (a service call or goal read, planned by the worker,
answered), the typed action and service (:mod:`~trajga_ros.ros.planner.typed_interface`), the
outputs (:mod:`~trajga_ros.ros.planner.publishers`, worded by
:mod:`~trajga_ros.ros.planner.status` and drawn by :mod:`~trajga_ros.ros.planner.markers`), the
settings the callbacks share (:mod:`~trajga_ros.ros.planner.node_settings`) and the arm read
from ``robot_description`` (:mod:`~trajga_ros.ros.planner.arm_description`). May import every
other subpackage of :mod:`trajga_ros.ros` but the client and the fake arm.
"""
