"""The ROS-free runtime the node drives: the stepping loop and its intake of commands and
requests, pacing against the wall clock, the publishing thread, cost accounting, thread
priority, the diagnostics window, the run options and the DDS transport choice."""
