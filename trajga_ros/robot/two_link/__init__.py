"""
The paper's planar two-link arm (Tian & Collins 2004, Fig. 1) behind the robot seam.

Modules: :mod:`~trajga_ros.robot.two_link.kinematics` (forward and analytic inverse kinematics
of the two links), :mod:`~trajga_ros.robot.two_link.collision` (the links as segments against
circular point obstacles, and the exact continuous certificate of a joint-space segment, the
numpy reference), :mod:`~trajga_ros.robot.two_link.certify` (that certificate, compiled when the
kernels are available) and :mod:`~trajga_ros.robot.two_link.robot` (:class:`TwoLinkRobot`, the
:class:`~trajga_ros.robot.Robot` protocol over them).
"""
