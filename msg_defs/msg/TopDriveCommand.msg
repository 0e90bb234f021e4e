# Top-drive speed setpoint sent to the drill-string simulator.
std_msgs/Header header
# Rotation speed setpoint of the top drive, rad/s, positive = drilling direction
# (right-hand rotation about the downward string axis x).
float64 speed
