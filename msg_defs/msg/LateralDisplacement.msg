# Lateral displacement of the string at the finite-element nodes. header.stamp is simulation time.
std_msgs/Header header
# Node positions along the string, m from the top, positive downward.
float64[] x
# Lateral displacement along y, m (y, z complete the right-handed frame with x downward).
float64[] y
# Lateral displacement along z, m.
float64[] z
# Radial displacement sqrt(y^2 + z^2), m, always >= 0.
float64[] radial
# True where the string touches the borehole wall (radial displacement beyond the gap).
bool[] contact
