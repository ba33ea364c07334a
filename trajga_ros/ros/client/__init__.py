"""
The command-line side of the ROS graph: ``trajga request`` and ``trajga demo``.

:mod:`~trajga_ros.ros.client.client` sends one request (service or, through
:mod:`~trajga_ros.ros.client.action_client`, the action) built by
:mod:`~trajga_ros.ros.client.client_inputs` (a serial arm's goal, scene and cloud:
:mod:`~trajga_ros.ros.client.chain_inputs`, :mod:`~trajga_ros.ros.client.scene_messages`,
published by :mod:`~trajga_ros.ros.client.scene_publisher`), and prints it with
:mod:`~trajga_ros.ros.client.action_report`; :mod:`~trajga_ros.ros.client.demo` runs both nodes
as processes and has the arm execute a plan (a serial arm's demo:
:mod:`~trajga_ros.ros.client.chain_demo`, set up by :mod:`~trajga_ros.ros.client.demo_setup`).
Imports :mod:`trajga_ros.ros.messages` and :mod:`trajga_ros.ros.support`; nothing of the nodes.
"""
