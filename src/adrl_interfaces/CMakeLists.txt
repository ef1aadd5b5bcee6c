cmake_minimum_required(VERSION 3.8)
project(adrl_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ActionComponent.msg"
  "msg/DiscoveredAction.msg"
  "msg/Discoveries.msg"
  "msg/EpisodeSummary.msg"
  "msg/PlaneAnswer.msg"
  "msg/PlaneDiscoveries.msg"
  "msg/PlaneDiscovery.msg"
  "msg/PlaneState.msg"
  "msg/PlaneTransition.msg"
  "msg/StepState.msg"
  "msg/Transition.msg"
  "srv/Cost.srv"
  "srv/CostBatch.srv"
  "srv/PlaneCostBatch.srv"
  "srv/Register.srv"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
