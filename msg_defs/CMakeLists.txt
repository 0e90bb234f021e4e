cmake_minimum_required(VERSION 3.14)
project(drillstring_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(action_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/BitState.msg"
  "msg/BlockCommand.msg"
  "msg/DrawworksState.msg"
  "msg/ForecastBand.msg"
  "msg/ForecastScenario.msg"
  "msg/LateralDisplacement.msg"
  "msg/MwdReport.msg"
  "msg/StickSlipMetrics.msg"
  "msg/SurfaceMeasurements.msg"
  "msg/TopDriveCommand.msg"
  "msg/TopDriveState.msg"
  "msg/WobCommand.msg"
  "srv/Step.srv"
  "action/Forecast.action"
  DEPENDENCIES action_msgs builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
