<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>trajga_ros</name>
  <version>0.1.0</version>
  <description>
    Collision-free trajectory planning for a planar two-link arm with a genetic algorithm over
    Hermite paths, time-parameterised with TOPP-RA: a pure numpy core, a command line and
    ROS 2 planner and fake-arm nodes.
  </description>

  <maintainer email="trajga@example.com">trajga_ros maintainers</maintainer>

  <license>Apache-2.0</license>

  <!-- ROS interfaces used by the nodes in trajga_ros.ros. -->
  <exec_depend>rclpy</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>action_msgs</exec_depend>
  <!-- The typed interface (PlanOutcome, PlanTrajectory, ComputeTrajectory): the interface
       package in trajga_interfaces/ of this repository, built by colcon alongside. -->
  <exec_depend>trajga_interfaces</exec_depend>

  <!-- The numpy core. -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <!-- The compiled kernels (trajga_ros.fast); without numba the numpy reference runs. -->
  <exec_depend>python3-numba</exec_depend>
  <!-- Collision meshes of the serial arms' URDFs (trajga_ros.robot.chain). -->
  <exec_depend>python3-trimesh</exec_depend>
  <!--
    matplotlib (python3-matplotlib) is optional: only the plot option of `trajga plan`
    needs it. (No double hyphen may appear inside an XML comment.)
  -->

  <!-- The test suite; lint runs with ruff configured like ament_flake8/ament_pep257
       (ruff.toml), installed from PyPI by `make test` (no rosdep key for ruff). -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-hypothesis</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
