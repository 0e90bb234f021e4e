# State of the bit. header.stamp is simulation time.
std_msgs/Header header
# Bit rotation speed, rad/s, positive = drilling direction.
float64 speed
# Rate of penetration: axial bit speed, m/s, positive downward (into the rock).
float64 rop
# Weight on bit: axial force of the rock on the bit, N, compressive positive (never negative).
float64 wob
# Torque on bit: resisting torque of the rock on the bit, N m, positive opposes drilling rotation.
float64 torque
# Depth drilled since the start (or the last reset), m, positive downward.
float64 depth
# True while the bit is in contact with the hole bottom.
bool on_bottom
