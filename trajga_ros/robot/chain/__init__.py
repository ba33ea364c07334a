"""
Serial chains read from a URDF: the robot model behind the seam (:class:`ChainRobot`).

``urdf`` reads the description, ``model`` cuts the chain, ``covering`` (with ``meshes`` and
``cache``) fits the spheres, ``kinematics``, ``distance``, ``collision`` and ``certificate`` are
the numpy reference, ``compiled`` packs the model for :mod:`trajga_ros.fast.chain_kernels`, and
``robot`` puts them together. ``inverse`` holds the numerical inverse kinematics.
"""
