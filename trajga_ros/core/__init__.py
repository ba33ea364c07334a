"""
The numpy core: arm model, collision, Hermite paths, objective, outcomes, time parameterisation.

Nothing here knows of the GA, of files or of ROS; every function is pure and vectorised.
"""
