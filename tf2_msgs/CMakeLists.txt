cmake_minimum_required(VERSION 3.8)
project(tf2_msgs)

# The interfaces of ROS 2 Jazzy's tf2_msgs (ros2/geometry2, BSD): the same definitions, so the same type
# hashes. The PyPI ROS wheels do not ship it. On a native Jazzy install this overlays the system's package
# with identical interfaces; `colcon build --packages-skip tf2_msgs` keeps the system's.
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TF2Error.msg"
  "msg/TFMessage.msg"
  "srv/FrameGraph.srv"
  "action/LookupTransform.action"
  DEPENDENCIES builtin_interfaces geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
