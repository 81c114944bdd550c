# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 6.3: obstacle at the mid-point, initial inequality gain
# u_x+(0) = u_y+(0) = 0.069 m/s^2 (W_in = 1.15, u+ = 0.06), the paper's mu_in = 0.02 and the
# one-sample force delay of solanes2018_asg_delay (the reasons are there). The paper's three
# initial values 0.165, 0.225 and 0.069 should converge to one value, about 0.138 m/s^2.
# 75 s (seven laps, as the other 6.x scenarios; the replay of a bundled run stays small): with
# T_s mu_in = 4e-4 m/s^2 per violated tick the gains need tens of laps, so the benchmark runs it
# for 600 s (--set duration=600).
# The pseudo-code's step (1/u+ = 17 times slower) is the override
# controller.updaters[1].step=weight (wbc study run solanes2018_gain_convergence runs both).
extends: solanes2018_asg_delay
name: solanes2018_initial_gain_0069_delay
description: ASG from 0.069 with mu_in = 0.02 and a one-sample force delay (Solanes 6.3).
duration: 75.0                   # [s]
overrides:
  - controller.stack.levels[0].tasks[1].gains=[1.15, 1.15]
