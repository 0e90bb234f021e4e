# The forecast of one scenario over N realizations of the random bit-rock law.
string name
# Time grid, s after the fork.
float64[] times
# Quantile levels of the bands, in (0, 1), increasing, dimensionless.
float64[] quantiles
# Bands, quantile-major (len(quantiles) x len(times)): row k holds quantile k at each time.
# Bit rotation speed, rad/s.
float64[] bit_speed
# Rate of penetration, m/s.
float64[] rop
# Weight on bit, N.
float64[] wob
# Surface (top-drive) torque, N m.
float64[] surface_torque
# Share of the realizations whose stick-slip severity (max - min) / (2 mean) of the bit speed
# over the horizon exceeds the goal's severity threshold, dimensionless.
float64 probability_stick_slip
# Share of the realizations in which the bit stalls at some time of the horizon: it turns
# slower than 0.1 times the top-drive speed, or the rock holds it (ROP = 0); dimensionless.
float64 probability_stall
# Quantiles (the levels of quantiles) of the realizations' mean ROP over the horizon, m/s.
float64[] mean_rop
# Wall time the forecast of this scenario took, s.
float64 wall_time
