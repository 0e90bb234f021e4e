# What the rig's surface sensors read (with their noise). header.stamp is simulation time.
std_msgs/Header header
# Hook load from the drill-line tension, N, tension positive.
float64 hook_load
# Torque the top drive applies to the string, N m, positive in the drilling direction.
float64 surface_torque
# Top-drive rotation speed, rad/s, positive = drilling direction.
float64 top_drive_speed
# Travelling block position below its start position, m, positive down.
float64 block_position
# Bit depth as the rig computes it: the string length plus the block travel, m measured depth.
float64 bit_depth
# Hole depth as the rig computes it: the deepest bit depth reached, m measured depth.
float64 hole_depth
