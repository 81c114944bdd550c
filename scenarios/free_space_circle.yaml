# yaml-language-server: $schema=../schemas/scenario.schema.json
# The panda tracks a horizontal circle (radius 80 mm, period 10 s: Solanes et al. 2018, 6.1 vi)
# with a fixed tool orientation, the posture task below it, 50 Hz control, 1 kHz plant.
name: free_space_circle
description: Free-space circle tracking with pose tracking over posture and hard joint limits.
robot: panda
duration: 20.0                 # [s] two revolutions
seed: 0
plant:
  dt: 0.001                    # [s] 1 kHz
  friction: true
controller:
  rate_hz: 50                  # [Hz] T_s = 20 ms as in Solanes
  solver: hqp                  # nullspace | hqp | weighted
  solver_options: {weighted: {backend: compiled}}   # options per solver name
  stack: free_space            # tasks/free_space.yaml
references:
  path:
    type: circle
    radius: 0.08               # [m]
    period: 10.0               # [s]
    ramp_time: 1.0             # [s] smooth start from rest
    # center omitted: the circle starts at the home tool position; rpy omitted: home orientation
metrics:
  tracking_start: 10.0         # [s] tracking_rms after the first period
