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
    'drillstring_msgs/msg/ForecastBand': (
        '# The forecast of one scenario over N realizations of the random bit-r'
        'ock law.\n'
        'string name\n'
        '# Time grid, s after the fork.\n'
        'float64[] times\n'
        '# Quantile levels of the bands, in (0, 1), increasing.\n'
        'float64[] quantiles\n'
        '# Bands, quantile-major (len(quantiles) x len(times)): row k holds qua'
        'ntile k at each time.\n'
        '# Bit rotation speed, rad/s.\n'
        'float64[] bit_speed\n'
        '# Rate of penetration, m/s.\n'
        'float64[] rop\n'
        '# Weight on bit, N.\n'
        'float64[] wob\n'
        '# Surface (top-drive) torque, N m.\n'
        'float64[] surface_torque\n'
        '# Share of the realizations whose stick-slip severity (max - min) / (2'
        ' mean) of the bit speed\n'
        "# over the horizon exceeds the goal's severity threshold.\n"
        'float64 probability_stick_slip\n'
        '# Share of the realizations in which the bit stalls at some time of th'
        'e horizon: it turns\n'
        '# slower than 0.1 times the top-drive speed, or the rock holds it (ROP'
        ' = 0).\n'
        'float64 probability_stall\n'
        "# Quantiles (the levels of quantiles) of the realizations' mean ROP o"
        'ver the horizon, m/s.\n'
        'float64[] mean_rop\n'
        '# Wall time the forecast of this scenario took, s.\n'
        'float64 wall_time\n'
    ),
    'drillstring_msgs/msg/ForecastScenario': (
        '# A what-if scenario of a forecast: setpoint schedules from the fork.'
        '\n'
        '# Each setpoint holds from its time until the next; before the first t'
        'ime, and for an empty\n'
        '# array, the setpoint the simulator had at the fork holds.\n'
        'string name\n'
        '# Times of the schedule, s after the fork, strictly increasing, within'
        ' the horizon.\n'
        'float64[] times\n'
        '# Top-drive speed setpoint from each time on, rad/s (empty, or one per'
        ' time).\n'
        'float64[] top_speed\n'
        '# Weight-on-bit setpoint from each time on, N (empty, or one per time)'
        '.\n'
        'float64[] wob\n'
    ),
    'drillstring_msgs/action/Forecast_Result': (
        '# Whether the forecast ran; message says why not, or what ran.\n'
        'bool success\n'
        'string message\n'
        "# Simulated time of the fork, s (the node's time).\n"
        'float64 start_time\n'
        '# One band per scenario, in the order of the goal.\n'
        'ForecastBand[] bands\n'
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
