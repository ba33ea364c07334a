"""The ``trajga`` command line: plan, plot, bench (request and demo live in ``trajga_ros.ros``)."""
