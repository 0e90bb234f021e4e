<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>drillstring_ros</name>
  <version>0.1.0</version>
  <description>
    Real-time stochastic nonlinear drill-string simulator (Ritto, Soize and Sampaio, COBEM 2009)
    as a ROS 2 node, with MCAP and rerun recordings and an offline command line.
  </description>
  <maintainer email="dev@drillstring.local">drillstring dev</maintainer>
  <license>Apache-2.0</license>

  <depend>rclpy</depend>
  <depend>rcl_interfaces</depend>
  <depend>builtin_interfaces</depend>
  <depend>std_msgs</depend>
  <depend>std_srvs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>drillstring_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>visualization_msgs</depend>
  <!-- no wheel on PyPI: make setup builds both from interfaces/ into the venv -->
  <depend>tf2_msgs</depend>
  <depend>simulation_interfaces</depend>

  <!-- launch/*.launch.py -->
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <!-- Ubuntu 24.04 packages (apt keys of rosdep) -->
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-tqdm</exec_depend>
  <!-- A pip key of rosdep; it brings mcap. numba and threadpoolctl have no rosdep key that
       resolves on Ubuntu 24.04: requirements-jazzy.txt and the README's Jazzy section. -->
  <exec_depend>mcap-ros2-support</exec_depend>

  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
