# yaml-language-server: $schema=../schemas/scenario.schema.json
# free_space_circle through the torque formulation: the controller commands joint torques
# (decision [q''; tau], dynamics as a hard equality), held over each 5 ms control period.
name: free_space_circle_torque
description: Free-space circle tracking with the torque formulation.
robot: panda
duration: 20.0                 # [s]
seed: 0
plant: {dt: 0.001, friction: true}   # [s]
controller:
  rate_hz: 200                 # [Hz]
  solver: hqp
  stack: free_space_torque
references:
  path: {type: circle, radius: 0.08, period: 10.0, ramp_time: 1.0}   # [m], [s], [s]
metrics:
  tracking_start: 10.0         # [s]
