# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 6.4 (ASG side) with the paper's adaptation speed mu_in = 0.02 and a one
# sample (20 ms) delay of the force reading: obstacle at the mid-point, initial inequality gain
# u_x+(0) = u_y+(0) = 0.069 m/s^2 (W_in = 1.15, u+ = 0.06). Its FSG twin is
# solanes2018_fsg_delay; the 6.3 runs (solanes2018_initial_gain_*_delay) extend it.
#
# Why the delay (3.6.2, 6.1): the paper gives delays as why a real system cannot cross a
# constraint boundary in one step (the remark after eq. 22), and its loop has them: the wrench
# comes from the Net F/T box over the network and the command is integrated into a velocity sent
# to the Sawyer's own controller (6.1 ii-iii), so what the controller reads at tick k is at least
# one control period old. One sample is the smallest delay of such a loop. Without it the
# command acts at once and eq. (22) finds the boundary crossed in one step almost every time:
# the gain then falls to about 0.04 m/s^2 from any start instead of converging near 0.138.
#
# Why eq. (21) is relaxed (relaxation: 3, the paper's "two or three" steps of the same remark):
# with the delay the loop cannot switch faster than every second sample, so eq. (21) as written
# (relaxation 1) counts its own chattering as "surface not crossed" and the equality gains grow
# without bound (measured: u_z+ from 0.038 to 0.49 m/s^2 in 150 s, then a safety stop at 100 N).
#
# Why mu_in = 0.02 here (the main job, solanes2018_obstacle_midpoint, uses 0.2): it is the
# paper's value (6.1 v), and with the delay the gain moves enough within a run. The step is read
# as eq. (22) is written (`step: gain`: u_x+ moves by T_s mu_in = 4e-4 m/s^2 per tick).
extends: solanes2018_obstacle_midpoint
name: solanes2018_asg_delay
description: ASG (eq. 22, mu_in = 0.02) from 0.069 with a one-sample force delay (Solanes 6.4).
duration: 75.0                   # [s] seven laps after the approach
plant:
  sensor: {cutoff_hz: 73.0, delay_samples: 1}   # [Hz], [controller samples]: 20 ms late
controller:
  updaters:
    - {type: switching_gain, task: force_equality, mu: 0.02, relaxation: 3}      # eq. 21 [1/s]
    - {type: inequality_switching_gain, task: force_limit, mu: 0.02, step: gain}  # eq. 22 [1/s]
overrides:
  - controller.stack.levels[0].tasks[1].gains=[1.15, 1.15]
