cmake_minimum_required(VERSION 3.8)
project(trajga_interfaces)

# The typed interface of the trajga_ros planner (see README.md). Builds the same way with colcon
# on a ROS 2 Jazzy install and, from the PyPI ROS wheels, with tools/install_interfaces.py.

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(action_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(nav_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(shape_msgs REQUIRED)
find_package(std_msgs REQUIRED)
find_package(trajectory_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/PlanOutcome.msg"
  "msg/CollisionObject.msg"
  "action/PlanTrajectory.action"
  "srv/ComputeTrajectory.srv"
  DEPENDENCIES action_msgs builtin_interfaces geometry_msgs nav_msgs sensor_msgs shape_msgs std_msgs
    trajectory_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
