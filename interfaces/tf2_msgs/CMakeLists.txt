# tf2_msgs/TFMessage (ros2/geometry2 0.39.1, tf2_msgs/msg/TFMessage.msg, unchanged): no wheel of
# it exists on PyPI. make setup builds it into the venv; a ROS 2 install has the real package.
cmake_minimum_required(VERSION 3.14)
project(tf2_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/TFMessage.msg"
  DEPENDENCIES builtin_interfaces geometry_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
