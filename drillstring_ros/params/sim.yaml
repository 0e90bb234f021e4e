# Parameters of the drillstring_sim node, for `--ros-args --params-file sim.yaml`.
# Values are the defaults. dt, delta, seed, initial_top_speed, max_top_speed and
# max_top_accel override the configuration file (config_file, '' = the package defaults,
# the paper's case); remove them from a copy of this file to keep the file's values.
# See docs/node.md for the meaning, unit and range of each parameter. The key /**/drillstring_sim
# applies the file to the node in any namespace (-r __ns:=/rig1); key it /** for a renamed node.
/**/drillstring_sim:
  ros__parameters:
    config_file: ''           # read-only
    duration: 0.0             # s of simulated time, 0 = until shut down
    dt: 0.0025                # s, integrator.dt (applies at the next ~/reset)
    publish_rate: 100.0       # Hz: control period and bit/state, top_drive/state, /clock
    lateral_rate: 10.0        # Hz of simulated time, drillstring/lateral (0 = off)
    real_time_factor: 1.0     # 1 = wall-clock pace, 0 = as fast as possible
    thread_priority: 50       # SCHED_FIFO priority of the node threads while paced, 0 = off
    delta: 0.0                # uncertainty.delta (applies at the next ~/reset)
    seed: 0                   # uncertainty.seed (applies at the next ~/reset)
    initial_top_speed: 5.215  # rad/s, operation.top_speed (applies at the next ~/reset)
    max_top_speed: 30.0       # rad/s, operation.max_top_speed (applies at the next ~/reset)
    max_top_accel: 2.0        # rad/s^2, operation.max_top_accel (applies at the next ~/reset)
    publish_clock: true
    start_paused: false       # read-only, true = nothing published before ~/pause false or ~/step
    reset_germ: 'next'        # a reset of the state: next (next realization) | same (the run again)
    lockstep: false           # read-only, true = wait for the controllers' answers each period
    lockstep_topics: 'top_drive/speed_cmd'  # read-only, comma-separated command topics awaited
    lockstep_timeout: 1.0     # wall s lock-step waits for an answer, then goes on (counted)
    stamp_origin: 'zero'      # read-only: zero (stamps from 0) | wall (from the wall-clock start)
    mcap_path: ''             # read-only, '' = no MCAP
    rerun: 'off'              # read-only: off | save | spawn | connect
    rrd_path: ''              # read-only, file for rerun 'save'
    overwrite: false          # read-only, replace existing recording files
    rerun_addr: ''            # read-only, viewer address for rerun 'connect'
    metrics_window: 0.0       # s, drillstring/metrics window, 0 = two torsional periods (reset)
