# driller schedule of the start-up sequence (launch/startup.launch.py): the string turned up from
# rest to the paper case's 5.2 rad/s over 10 s while off bottom; the auto-driller does the rest.
# Times in s of simulated time, top_speed in rad/s; ramp: s to reach the new value.
steps:
  - {time: 0.0, top_speed: 0.0}
  - {time: 1.0, top_speed: 5.215, ramp: 10.0}
