# A what-if scenario of a forecast: setpoint schedules from the fork.
# Each setpoint holds from its time until the next; before the first time, and for an empty
# array, the setpoint the simulator had at the fork holds.
string name
# Times of the schedule, s after the fork, strictly increasing, within the horizon.
float64[] times
# Top-drive speed setpoint from each time on, rad/s (empty, or one per time).
float64[] top_speed
# Weight-on-bit setpoint from each time on, N (empty, or one per time).
float64[] wob
