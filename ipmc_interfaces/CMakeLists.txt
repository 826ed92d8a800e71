cmake_minimum_required(VERSION 3.8)
project(ipmc_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ActuatorState.msg"
  "msg/ControllerState.msg"
  "msg/DeviceCommand.msg"
  "msg/DeviceState.msg"
  "msg/ExperimentSamples.msg"
  "msg/RecorderStatus.msg"
  "msg/ReferenceSpec.msg"
  "msg/VoltageCommand.msg"
  "srv/ResetPlant.srv"
  "srv/StartExperiment.srv"
  "srv/StartRecording.srv"
  "srv/StartStepper.srv"
  "srv/StopRecording.srv"
  "action/RunExperiment.action"
  "action/Tune.action"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
