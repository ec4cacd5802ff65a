cmake_minimum_required(VERSION 3.8)
project(cdpr_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(nav_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/EndEffectorSample.msg"
  "msg/Trajectory.msg"
  "msg/FeedforwardReference.msg"
  "msg/TorqueCommand.msg"
  "msg/ActuatorState.msg"
  "msg/PlantState.msg"
  "msg/PlantStateChunk.msg"
  "msg/TorqueCommandChunk.msg"
  "msg/Status.msg"
  "msg/ReferenceRequest.msg"
  "msg/ControllerState.msg"
  "srv/LoadTrajectory.srv"
  "srv/SetReferenceModel.srv"
  "action/FollowPath.action"
  DEPENDENCIES std_msgs builtin_interfaces geometry_msgs nav_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
