# Simulator configuration of the start-up sequence (launch/startup.launch.py), merged over the
# defaults: the block on the drill line, the bit 1 m off bottom and still, the rig's sensors
# with noise, and a harder layer 0.3 m below the hole bottom (a1, a2, a3 halved: half the ROP
# at the same WOB). The auto-driller lowers, tags, holds 100 kN and drills into it.
hoisting: {model: block}
operation: {start: off_bottom, off_bottom_clearance: 1.0, top_speed: 0.0}
formation:
  layers:
    - {name: harder, top: 1601.3, a1: 1.7145e-3, a2: 2.836e-8, a3: 6.87e-5}
sensors:
  noise: {hook_load: 2.0e+3, surface_torque: 100.0, top_drive_speed: 0.01, block_position: 0.001,
          bit_depth: 0.001, hole_depth: 0.001}
