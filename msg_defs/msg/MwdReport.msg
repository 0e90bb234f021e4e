# Downhole values sent up by MWD mud-pulse telemetry. header.stamp is the end of the measured
# window; the report is received a telemetry delay later.
std_msgs/Header header
# Length of the measured window, s.
float64 window
# Mean bit rotation speed over the window, rad/s.
float64 bit_speed_mean
# Minimum bit rotation speed over the window, rad/s.
float64 bit_speed_min
# Maximum bit rotation speed over the window, rad/s.
float64 bit_speed_max
# Mean weight on bit over the window, N, compressive positive.
float64 wob
# Mean torque on bit over the window, N m, positive opposes drilling rotation.
float64 torque
