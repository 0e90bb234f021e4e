# Default configuration: the paper's case (Ritto, Soize & Sampaio, COBEM 2009, appendix B).
# SI units everywhere: m, kg, s, N, Pa, rad. A user file gives only what it changes; it is
# merged over this one (mappings merged key by key, lists replaced whole).

geometry:
  # Sections from the top (x = 0) down to the bit; x points downward.
  sections:
    - {name: drill_pipe, length: 1400.0, outer_diameter: 0.127, inner_diameter: 0.095}
    - {name: drill_collar, length: 200.0, outer_diameter: 0.2286, inner_diameter: 0.0762}
  borehole_diameter: 0.3          # m, D_ch

material:
  young_modulus: 210.0e+9         # Pa
  density: 7850.0                 # kg/m^3
  poisson_ratio: 0.29             # -
  shear_factor: 0.857142857       # -, Timoshenko k_s = 6/7

gravity: 9.81                     # m/s^2, 0 switches gravity off

fluid:
  density: 1200.0                 # kg/m^3, 0 = no drilling fluid
  inlet_speed: 1.5                # m/s, mean flow speed in the drill-pipe bore at x = 0
  drag_coefficient: 0.0125        # -, C_f of the annular flow
  viscous_damping: 0.0            # N s/m^2, k: extra lateral viscous damping per length
  pressure_model: effective       # effective: buoyed effective tension, only the flow's excess
                                  # pressure in K_f; paper: eq. 4 read literally, true tension
                                  # and the full pressure in K_f (docs/modes.md)

bit_rock:                         # Tucker & Wang law, docs/theory.md §7
  a1: 3.429e-3                    # m/s
  a2: 5.672e-8                    # m/(N s)
  a3: 1.374e-4                    # m/rad
  a4: 9.537e+6                    # N rad
  a5: 1.475e+3                    # N m
  regularization: 2.0             # rad/s, e in Z(w) = w / sqrt(w^2 + e^2)

contact:                          # impact and rubbing against the borehole wall
  stiffness: 1.0e+8               # N/m, k_ip
  friction: 0.0005                # -, mu_ip
  smoothing_speed: 0.01           # rad/s, width of the smoothed sign of the rubbing torque

stabilizers:                      # lateral springs; [] = none
  - {position: 1400.0, stiffness: 17.5e+6}   # m from the top, N/m

damping:                          # C = alpha (M + M_f) + beta (K + K_f + K_g)
  alpha: 0.01                     # 1/s
  beta: 0.0003                    # s

discretization:
  elements: 56                    # finite elements along the string, split by section length
  modes: {lateral: 158, torsional: 4, axial: 3}   # elastic modes kept; plus 2 rigid-body modes
  gauss_points: 4                 # quadrature points per element for the nonlinear forces
  torsional_basis: free_free      # free_free: the paper's normal modes (top rotation free in
                                  # the eigenproblem, imposed by a multiplier); held_top: rigid
                                  # rotation + modes with the top held (Craig-Bampton): with the
                                  # same 4 modes, mean ROP within 0.01 % of the converged value
                                  # against 0.8 % (docs/dynamics.md)

physics:                          # switches for the terms of eq. 10 (all on = the paper)
  lateral: true                   # lateral dynamics (off = axial-torsional model only)
  finite_strain: true             # f_se: higher-order strain-energy forces
  gyroscopic: true                # f_ke: quadratic kinetic (gyroscopic) forces
  impacts: true                   # f_ip: impact and rubbing against the borehole
  bit_rock: true                  # f_br: bit-rock law (off = the bit never touches the rock)

operation:
  top_speed: 5.215                # rad/s, top-drive speed (0.83 Hz in the paper); in
                                  # [0, max_top_speed]: the top drive does not reverse
  initial_wob: 100.0e+3           # N, reaction of the rock at t = 0 (f_c); sets the hook load;
                                  # in [0, max_wob] and below the helical buckling load
                                  # (checked when the model is built)
  initial_lateral_deflection: 0.01  # m, peak of the initial lateral deflection (xy plane)
  initial_lateral_shape: bow      # bow: half-sine from the top to the first stabilizer (the
                                  # whole drill pipe, peak at 700 m); lowest_mode: the lowest
                                  # lateral mode, confined to the collars (dynamics/initial_state.py)
  initial_twist: false            # true: start from the static twist that carries the initial
                                  # TOB (steady drilling); false: untwisted string
  max_top_speed: 30.0             # rad/s, largest accepted top-drive setpoint
  max_top_accel: 2.0              # rad/s^2, top-drive acceleration limit
  max_wob: 400.0e+3               # N, largest accepted WOB setpoint (Simulator.set_wob_setpoint;
                                  # the helical buckling load also bounds it)
  wob_rate: 10.0e+3               # N/s, rate limit of the hook load (and of the static WOB)
  wob_stiffness_step: 1.0e+3      # N, change of the static WOB after which the geometric
                                  # stiffness and the step operators are rebuilt
  start: on_bottom                # on_bottom: the paper's start, bit on the rock at initial_wob;
                                  # off_bottom: the string hangs in the hole, bit turning above
                                  # the bottom (static WOB 0, hook load = buoyed weight)
  off_bottom_clearance: 1.0       # m, bit above the hole bottom at an off_bottom start

hoisting:                         # docs/theory.md §11: the rig's axial boundary condition
  model: hook_load                # hook_load: the paper's commanded hook force (WOB setpoint);
                                  # block: a travelling block on the drill line, its velocity
                                  # commanded (Simulator.set_block_velocity), the hook load the
                                  # line's force
  line_stiffness: 1.63e+7         # N/m, k = n E_r A_m / L of n = 10 lines strung, a 1-3/8 in
                                  # (34.9 mm) 6x19 IWRC drilling line, metallic area
                                  # A_m = 0.40 d^2 = 4.88e-4 m^2, rope modulus E_r = 100 GPa
                                  # (both from the Wire Rope Users Manual, Wire Rope Technical
                                  # Board, 4th ed.), L = 30 m from crown to block; the derrick
                                  # (far stiffer) left out
  block_mass: 20.0e+3             # kg, travelling block, hook and top drive moving with the
                                  # top of the string
  max_block_speed: 1.0            # m/s, largest accepted block velocity command magnitude
  max_block_accel: 0.5            # m/s^2, the drawworks' acceleration limit of the block

formation:                        # bit-rock law by depth (dynamics/rig/formation.py)
  layers: []                      # [{name, top: measured depth m, a1..a5 (any subset; the
                                  # others from bit_rock)}], tops increasing; the law changes at
                                  # the first control-period boundary after the hole bottom
                                  # crosses a top

top_drive:                        # docs/controls.md: values, sources, closed-loop figures
  model: kinematic                # kinematic: speed imposed, rate-limited (the paper's case);
                                  # pi: rotor inertia + PI speed loop + motor torque limit
  inertia: 2000.0                 # kg m^2, rotor, gear and quill referred to the quill
  kp: 1.0e+4                      # N m s/rad, proportional gain of the speed loop
  ki: 2.0e+4                      # N m/rad, integral gain (loop: 3.16 rad/s, damping 0.79)
  max_torque: 50.8e+3             # N m, motor torque limit (37,500 ft lbf continuous)

integrator:                       # implicit Newmark with predictor and fixed point
  dt: 0.0025                      # s (convergence study: docs/dynamics.md, make convergence)
  tolerance: 1.0e-8               # relative change of the generalized coordinates per iteration
  max_iterations: 30              # per step, then the step is halved
  newmark_beta: 0.25              # average acceleration
  newmark_gamma: 0.5

uncertainty:                      # nonparametric model of the bit-rock law
  delta: 0.0                      # dispersion of the random germ G, 0 <= delta < sqrt(3/7)
  seed: 0                         # seed of the germ draw

sensors:                          # what a rig measures (rig/surface, rig/mwd; docs/rig.md)
  noise:                          # standard deviations of Gaussian noise on rig/surface; 0 = exact
    hook_load: 0.0                # N
    surface_torque: 0.0           # N m
    top_drive_speed: 0.0          # rad/s
    block_position: 0.0           # m
    bit_depth: 0.0                # m
    hole_depth: 0.0               # m
  seed: -1                        # seed of the noise; -1: the run's seed (same seed, same bits)
  mwd:                            # mud-pulse telemetry of the downhole values (rig/mwd)
    period: 15.0                  # s, one frame of 6 values x 12 bits + 16 sync bits = 88 bits
                                  # at 6 bit/s (mud pulse: 1 to 12 bit/s) takes ~15 s
    delay: 17.0                   # s, the frame's transmission (15 s), the pressure wave up
                                  # 1600 m of mud (~1.2 s at ~1300 m/s) and decoding
