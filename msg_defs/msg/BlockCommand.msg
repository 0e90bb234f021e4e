# Travelling-block velocity command sent to the drill-string simulator (drawworks).
std_msgs/Header header
# Block velocity setpoint, m/s, positive lowers the string.
float64 velocity
