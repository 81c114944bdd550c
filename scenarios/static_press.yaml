# yaml-language-server: $schema=../schemas/scenario.schema.json
# Static press: the flat tool, held perpendicular, is driven 2 mm into a flat elastic surface
# and held there. At rest the normal force must equal K_e * penetration (penalty contact).
name: static_press
description: Flat tool held at a fixed depth in an elastic plane.
robot: panda
duration: 4.0                  # [s]
seed: 0
plant:
  dt: 0.001                    # [s]
  surface:
    position: [0.0, 0.0, 0.380]   # [m] the home tool face is 3.5 mm above it
    stiffness: 10000.0         # K_e [N/m]
    damping: 50.0              # D_e [N s/m]
    mu: 0.02                   # [-]
  sensor: {cutoff_hz: 73.0}    # [Hz]
  safety: {max_normal_force: 100.0, max_lateral_force: 60.0}   # [N]
controller:
  rate_hz: 50                  # [Hz]
  solver: hqp
  stack: hold_pose
references:
  path:
    type: fixed
    position: [0.4303, 0.0, 0.378]   # [m] 2 mm below the surface
