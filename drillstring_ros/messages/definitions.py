"""Message definitions (.msg texts) of every type the recorders write.

Copies of ``msg_defs/msg/*.msg`` (drillstring_msgs) and of the ROS 2 Jazzy standard types
they depend on, so that schemas can be built without a ROS install.
``tests/recorders/mcap/test_mcap_recorder.py`` checks them equal to the files they copy. The types
of the standard views are in :mod:`drillstring_ros.messages.view_definitions`.
"""

from drillstring_ros.messages.view_definitions import VIEW_MSG_TEXTS

MSG_TEXTS: dict[str, str] = {
    'drillstring_msgs/msg/BitState': (
        '# State of the bit. header.stamp is simulation time.\n'
        'std_msgs/Header header\n'
        '# Bit rotation speed, rad/s, positive = drilling direction.\n'
        'float64 speed\n'
        '# Rate of penetration: axial bit speed, m/s, positive downward (into t'
        'he rock).\n'
        'float64 rop\n'
        '# Weight on bit: axial force of the rock on the bit, N, compressive po'
        'sitive (never negative).\n'
        'float64 wob\n'
        '# Torque on bit: resisting torque of the rock on the bit, N m, positiv'
        'e opposes drilling rotation.\n'
        'float64 torque\n'
        '# Depth drilled since the start (or the last reset), m, positive downw'
        'ard.\n'
        'float64 depth\n'
        '# True while the bit is in contact with the hole bottom.\n'
        'bool on_bottom\n'
    ),
    'drillstring_msgs/msg/BlockCommand': (
        '# Travelling-block velocity command sent to the drill-string simulator'
        ' (drawworks).\n'
        'std_msgs/Header header\n'
        '# Block velocity setpoint, m/s, positive lowers the string.\n'
        'float64 velocity\n'
    ),
    'drillstring_msgs/msg/DrawworksState': (
        '# State of the drawworks. header.stamp is simulation time.\n'
        'std_msgs/Header header\n'
        '# Travelling block position below its start position, m, positive down'
        '.\n'
        'float64 block_position\n'
        '# Travelling block velocity, m/s, positive lowers the string.\n'
        'float64 block_velocity\n'
        '# Hook load: axial force carried by the hook, N, tension positive.\n'
        'float64 hook_load\n'
    ),
    'drillstring_msgs/msg/LateralDisplacement': (
        '# Lateral displacement of the string at the finite-element nodes. head'
        'er.stamp is simulation time.\n'
        'std_msgs/Header header\n'
        '# Node positions along the string, m from the top, positive downward.\n'
        'float64[] x\n'
        '# Lateral displacement along y, m (y, z complete the right-handed fram'
        'e with x downward).\n'
        'float64[] y\n'
        '# Lateral displacement along z, m.\n'
        'float64[] z\n'
        '# Radial displacement sqrt(y^2 + z^2), m, always >= 0.\n'
        'float64[] radial\n'
        '# True where the string touches the borehole wall (radial displacement'
        ' beyond the gap).\n'
        'bool[] contact\n'
    ),
    'drillstring_msgs/msg/MwdReport': (
        '# Downhole values sent up by MWD mud-pulse telemetry. header.stamp is '
        'the end of the measured\n'
        '# window; the report is received a telemetry delay later.\n'
        'std_msgs/Header header\n'
        '# Length of the measured window, s.\n'
        'float64 window\n'
        '# Mean bit rotation speed over the window, rad/s.\n'
        'float64 bit_speed_mean\n'
        '# Minimum bit rotation speed over the window, rad/s.\n'
        'float64 bit_speed_min\n'
        '# Maximum bit rotation speed over the window, rad/s.\n'
        'float64 bit_speed_max\n'
        '# Mean weight on bit over the window, N, compressive positive.\n'
        'float64 wob\n'
        '# Mean torque on bit over the window, N m, positive opposes drilling r'
        'otation.\n'
        'float64 torque\n'
    ),
    'drillstring_msgs/msg/StickSlipMetrics': (
        '# Stick-slip metrics over a sliding window of samples. header.stamp is'
        ' the simulation time of\n'
        '# the last sample of the window.\n'
        'std_msgs/Header header\n'
        '# Length of time the window covers, s (first to last sample).\n'
        'float64 window\n'
        '# Stick-slip severity (max - min) / (2 mean) of the bit speed over the'
        ' window, dimensionless.\n'
        'float64 severity\n'
        '# Share of the samples of the window with the bit speed below 0.1 time'
        's the top speed,\n'
        '# dimensionless, 0 to 1.\n'
        'float64 stall_fraction\n'
        '# Mean rate of penetration over the window, m/s, positive downward.\n'
        'float64 mean_rop\n'
        '# Mean weight on bit over the window, N, compressive positive.\n'
        'float64 mean_wob\n'
        "# Mean surface torque (the top drive's torque on the string) over the "
        'window, N m.\n'
        'float64 mean_surface_torque\n'
        '# Mechanical specific energy (Teale) over the window, Pa (J/m^3); infi'
        'nite when the mean ROP\n'
        '# is not positive.\n'
        'float64 mse\n'
    ),
    'drillstring_msgs/msg/SurfaceMeasurements': (
        "# What the rig's surface sensors read (with their noise). header.stamp"
        ' is simulation time.\n'
        'std_msgs/Header header\n'
        '# Hook load from the drill-line tension, N, tension positive.\n'
        'float64 hook_load\n'
        '# Torque the top drive applies to the string, N m, positive in the dri'
        'lling direction.\n'
        'float64 surface_torque\n'
        '# Top-drive rotation speed, rad/s, positive = drilling direction.\n'
        'float64 top_drive_speed\n'
        '# Travelling block position below its start position, m, positive down'
        '.\n'
        'float64 block_position\n'
        '# Bit depth as the rig computes it: the string length plus the block t'
        'ravel, m measured depth.\n'
        'float64 bit_depth\n'
        '# Hole depth as the rig computes it: the deepest bit depth reached, m '
        'measured depth.\n'
        'float64 hole_depth\n'
    ),
    'drillstring_msgs/msg/TopDriveCommand': (
        '# Top-drive speed setpoint sent to the drill-string simulator.\n'
        'std_msgs/Header header\n'
        '# Rotation speed setpoint of the top drive, rad/s, positive = drilling'
        ' direction\n'
        '# (right-hand rotation about the downward string axis x).\n'
        'float64 speed\n'
    ),
    'drillstring_msgs/msg/TopDriveState': (
        '# State of the top drive. header.stamp is simulation time.\n'
        'std_msgs/Header header\n'
        '# Top-drive rotation speed, rad/s, positive = drilling direction.\n'
        'float64 speed\n'
        '# Torque the top drive applies to the string, N m, positive in the dri'
        'lling direction.\n'
        'float64 torque\n'
        '# Hook load: axial force carried by the hook, N, tension positive.\n'
        'float64 hook_load\n'
    ),
    'drillstring_msgs/msg/WobCommand': (
        '# Weight-on-bit setpoint sent to the drill-string simulator (drawworks'
        ').\n'
        'std_msgs/Header header\n'
        '# Weight-on-bit setpoint: axial force of the rock on the bit, N, compr'
        'essive positive.\n'
        'float64 wob\n'
    ),
    'builtin_interfaces/msg/Time': (
        '# This message communicates ROS Time defined here:\n'
        '# https://design.ros2.org/articles/clock_and_time.html\n'
        '\n'
        '# The seconds component, valid over all int32 values.\n'
        'int32 sec\n'
        '\n'
        '# The nanoseconds component, valid in the range [0, 1e9), to be added '
        'to the seconds component. \n'
        '# e.g.\n'
        '# The time -1.7 seconds is represented as {sec: -2, nanosec: 3e8}\n'
        '# The time 1.7 seconds is represented as {sec: 1, nanosec: 7e8}\n'
        'uint32 nanosec\n'
    ),
    'std_msgs/msg/Header': (
        '# Standard metadata for higher-level stamped data types.\n'
        '# This is generally used to communicate timestamped data\n'
        '# in a particular coordinate frame.\n'
        '\n'
        '# Two-integer timestamp that is expressed as seconds and nanoseconds.\n'
        'builtin_interfaces/Time stamp\n'
        '\n'
        '# Transform frame with which this data is associated.\n'
        'string frame_id\n'
    ),
    'rosgraph_msgs/msg/Clock': (
        '# This message communicates the current time.\n'
        '#\n'
        '# For more information, see https://design.ros2.org/articles/clock_and'
        '_time.html.\n'
        'builtin_interfaces/Time clock\n'
    ),
    'diagnostic_msgs/msg/DiagnosticArray': (
        '# This message is used to send diagnostic information about the state '
        'of the robot.\n'
        'std_msgs/Header header # for timestamp\n'
        'DiagnosticStatus[] status # an array of components being reported on\n'
    ),
    'diagnostic_msgs/msg/DiagnosticStatus': (
        '# This message holds the status of an individual component of the robo'
        't.\n'
        '\n'
        '# Possible levels of operations.\n'
        'byte OK=0\n'
        'byte WARN=1\n'
        'byte ERROR=2\n'
        'byte STALE=3\n'
        '\n'
        '# Level of operation enumerated above.\n'
        'byte level\n'
        '# A description of the test/component reporting.\n'
        'string name\n'
        '# A description of the status.\n'
        'string message\n'
        '# A hardware unique string.\n'
        'string hardware_id\n'
        '# An array of values associated with the status.\n'
        'KeyValue[] values\n'
        '\n'
    ),
    'diagnostic_msgs/msg/KeyValue': (
        '# What to label this value when viewing.\n'
        'string key\n'
        '# A value to track over time.\n'
        'string value\n'
    ),
    **VIEW_MSG_TEXTS,
}
