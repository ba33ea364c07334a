"""
The load test of the planner node (``make load``; ``python -m benchmarks.load``).

:mod:`~benchmarks.load.run` starts a planner node process and calls it from several clients,
:mod:`~benchmarks.load.graph` is the clients' ROS graph, :mod:`~benchmarks.load.report` what is
measured and printed.
"""
