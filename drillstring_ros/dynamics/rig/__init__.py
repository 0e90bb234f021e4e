"""Rig equipment at the top of the string: the top drive (speed control, acceleration limit)
and the drawworks (hook load and WOB-setpoint bounds)."""
