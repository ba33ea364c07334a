"""
Packaging of trajga_ros as a standard ament_python package.

The same file serves two installers: ``colcon build`` on a ROS 2 machine (scripts go to
``lib/trajga_ros`` through setup.cfg, so ``ros2 run trajga_ros planner_node`` finds them) and
``pip install`` into a virtual environment (scripts go to ``bin``; the share files land under the
environment's prefix, where ament_index finds them once ``AMENT_PREFIX_PATH`` includes it).
"""

import os

from setuptools import find_packages, setup

package_name = 'trajga_ros'
here = os.path.dirname(os.path.abspath(__file__))


def config_data_files() -> list[tuple[str, list[str]]]:
    """
    Map every file under ``config/`` to ``share/trajga_ros/config/``, keeping subfolders.

    Globbing (rather than listing files) keeps the build working while some config files do
    not exist yet, and installs new scenarios without editing this file.

    :return: ``data_files`` entries ``(install_dir, [source paths relative to setup.py])``.
    """
    entries: dict[str, list[str]] = {}
    for root, dirs, files in os.walk(os.path.join(here, 'config')):
        dirs.sort()  # a stable order gives reproducible wheels and install records
        relative_root = os.path.relpath(root, here)
        sources = [os.path.join(relative_root, name) for name in sorted(files)]
        if sources:
            entries[os.path.join('share', package_name, relative_root)] = sources
    return sorted(entries.items())


setup(
    name=package_name,
    version='0.1.0',
    # Only the package itself: test/ and benchmarks/ must never become top-level packages.
    packages=find_packages(include=[package_name, package_name + '.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        *config_data_files(),
    ],
    python_requires='>=3.10',
    # What the numpy core needs at run time. Safe for colcon: its ament_python build runs
    # `setup.py install --single-version-externally-managed` (and `develop --no-deps` with
    # --symlink-install), which never resolves these, and the generated scripts load their entry
    # point through importlib.metadata without checking requirements. On a ROS machine numpy,
    # yaml, scipy and numba come from rosdep (package.xml).
    install_requires=[
        'setuptools',
        # numba 0.68 supports numpy up to 2.5: the compiled kernels (trajga_ros.fast). Only
        # TRAJGA_NO_COMPILE=1 runs the numpy reference quietly; without numba, asking for the
        # kernels raises trajga_ros.fast.KernelsUnavailable (trajga plan says so and goes on).
        'numpy>=1.24,<2.6',
        'numba>=0.60',
        'pyyaml',
        'scipy',
        # Collision meshes (STL, OBJ, DAE) of the serial arms' URDFs (trajga_ros.robot.chain).
        'trimesh',
    ],
    extras_require={
        # ROS 2 Jazzy from PyPI wheels, for machines without a ROS install. Never a hard
        # requirement: on a robot rclpy and the messages come from the ROS distribution.
        'ros': ['ros-jazzy-rclpy[fastrtps]', 'ros-jazzy-common-interfaces'],
        # Pinned ruff: its rule set changes between releases, and lint is part of `make test`.
        # toppra is the test oracle of the time parameterisation (trajga_ros.core.topp).
        # pin (Pinocchio, which brings coal) is the independent checker of the serial arms'
        # paths (benchmarks/chain_check.py): exact distances on the URDF's own meshes.
        'test': ['pytest', 'pytest-timeout', 'hypothesis', 'ruff==0.17.7', 'toppra', 'pin',
                 'coal'],
        'plot': ['matplotlib'],
        # Peers of the comparison benchmark (benchmarks/compare.py), never run-time needs.
        # ompl 2.x: the 1.x Python bindings have another API.
        'bench': ['ompl>=2.0', 'cma', 'deap', 'matplotlib'],
    },
    maintainer='trajga_ros maintainers',
    maintainer_email='trajga@example.com',
    description=(
        'Collision-free trajectory planning for a planar two-link arm with a genetic algorithm '
        'over Hermite paths, with ROS 2 planner and fake-arm nodes.'
    ),
    license='Apache-2.0',
    keywords=['ROS', 'ROS 2', 'motion planning', 'genetic algorithm'],
    classifiers=[
        'Intended Audience :: Developers',
        'Programming Language :: Python :: 3',
        'Topic :: Scientific/Engineering',
    ],
    entry_points={
        'console_scripts': [
            'trajga = trajga_ros.cli.main:main',
            # The launchers check the nodes' run-time packages before importing them, so a
            # missing one ends in one line, not a traceback (trajga_ros.ros.dependencies).
            'planner_node = trajga_ros.ros.dependencies:planner_node',
            'fake_arm_node = trajga_ros.ros.dependencies:fake_arm_node',
        ],
    },
)
