# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 6.4: fixed switching gain (FSG) for the obstacle inequality, obstacle at
# the mid-point, u_x+ = u_y+ = 0.069 m/s^2 throughout; its adaptive counterpart (ASG) from the
# same initial value is solanes2018_initial_gain_0069.
extends: solanes2018_obstacle_midpoint
name: solanes2018_fsg
description: obstacle inequality with a fixed switching gain 0.069 (Solanes 6.4, FSG).
duration: 75.0                   # [s] as solanes2018_initial_gain_0069
controller:
  updaters:
    - {type: switching_gain, task: force_equality, mu: 0.02}   # eq. 21; no eq. 22: FSG
overrides:
  - controller.stack.levels[0].tasks[1].gains=[1.15, 1.15]
