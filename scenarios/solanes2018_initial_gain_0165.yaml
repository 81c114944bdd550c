# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 6.3: obstacle at the mid-point, initial inequality switching gain
# u_x+(0) = u_y+(0) = 0.165 m/s^2 (W_in = 2.75 with u+ = 0.06); the adaptive law (22) should bring
# the three initial values 0.165, 0.225 and 0.069 to the same gain.
extends: solanes2018_obstacle_midpoint
name: solanes2018_initial_gain_0165
description: ASMC, obstacle at the mid-point, initial inequality gain 0.165 (Solanes 6.3).
duration: 75.0                   # [s] seven laps after the approach
overrides:
  - controller.stack.levels[0].tasks[1].gains=[2.75, 2.75]
