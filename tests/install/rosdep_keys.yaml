# How rosdep resolves the dependency keys of package.xml and msg_defs/package.xml
# on Ubuntu, from https://github.com/ros/rosdistro (rosdep/base.yaml,
# rosdep/python.yaml, jazzy/distribution.yaml). null: no such key.
# Written by scripts/extract_rosdep_keys.py.
source:
  commit: 8468e88ccd523427f9131e39d2af0938f1c298b2
  date: '2026-08-22'
keys:
  action_msgs:
    jazzy: rcl_interfaces
  ament_cmake:
    jazzy: ament_cmake
  ament_index_python:
    jazzy: ament_index
  builtin_interfaces:
    jazzy: rcl_interfaces
  diagnostic_msgs:
    jazzy: common_interfaces
  drillstring_msgs: null
  geometry_msgs:
    jazzy: common_interfaces
  launch:
    jazzy: launch
  launch_ros:
    jazzy: launch_ros
  mcap-ros2-support:
    ubuntu:
      pip:
        packages:
        - mcap-ros2-support
  python3-dask: null
  python3-matplotlib:
    ubuntu:
    - python3-matplotlib
  python3-numba:
    ubuntu:
    - python3-numba
  python3-numpy:
    ubuntu:
    - python3-numpy
  python3-pytest:
    ubuntu:
    - python3-pytest
  python3-pytest-timeout:
    ubuntu:
    - python3-pytest-timeout
  python3-rerun-sdk: null
  python3-scipy:
    ubuntu:
    - python3-scipy
  python3-threadpoolctl: null
  python3-tqdm:
    ubuntu:
      '*':
      - python3-tqdm
  python3-yaml:
    ubuntu:
    - python3-yaml
  rcl_interfaces:
    jazzy: rcl_interfaces
  rclpy:
    jazzy: rclpy
  rosgraph_msgs:
    jazzy: rcl_interfaces
  rosidl_default_generators:
    jazzy: rosidl_defaults
  rosidl_default_runtime:
    jazzy: rosidl_defaults
  simulation_interfaces:
    jazzy: simulation_interfaces
  std_msgs:
    jazzy: common_interfaces
  std_srvs:
    jazzy: common_interfaces
  tf2_msgs:
    jazzy: geometry2
  visualization_msgs:
    jazzy: common_interfaces
