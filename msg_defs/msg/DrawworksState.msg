# State of the drawworks. header.stamp is simulation time.
std_msgs/Header header
# Travelling block position below its start position, m, positive down.
float64 block_position
# Travelling block velocity, m/s, positive lowers the string.
float64 block_velocity
# Hook load: axial force carried by the hook, N, tension positive.
float64 hook_load
