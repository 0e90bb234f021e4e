<?xml version="1.0"?>
<package format="3">
  <name>tf2_msgs</name>
  <version>0.39.1</version>
  <description>tf2_msgs/TFMessage for the drillstring_ros venv (a ROS 2 install has the real package).</description>
  <maintainer email="none@example.com">drillstring_ros</maintainer>
  <license>BSD</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>builtin_interfaces</depend>
  <depend>geometry_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
