"""
A planning request and its job: read from the latest inputs, planned by the worker thread.

:mod:`~trajga_ros.ros.requests.inputs` keeps the latest start, goal and obstacles,
:mod:`~trajga_ros.ros.requests.scene_inputs` the collision objects by id and the latest cloud,
:mod:`~trajga_ros.ros.requests.request` reads one request from them (and from a ``GetPlan`` call),
:mod:`~trajga_ros.ros.requests.typed_messages` from the typed interface's messages;
:mod:`~trajga_ros.ros.requests.job` is one plan in flight, :mod:`~trajga_ros.ros.requests.worker`
the thread that plans it, :mod:`~trajga_ros.ros.requests.progress` what it reports meanwhile.
Imports :mod:`trajga_ros.ros.messages` and :mod:`trajga_ros.ros.support` of the ROS shell.
"""
