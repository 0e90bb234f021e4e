# State of the top drive. header.stamp is simulation time.
std_msgs/Header header
# Top-drive rotation speed, rad/s, positive = drilling direction.
float64 speed
# Torque the top drive applies to the string, N m, positive in the drilling direction.
float64 torque
# Hook load: axial force carried by the hook, N, tension positive.
float64 hook_load
