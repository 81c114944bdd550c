# yaml-language-server: $schema=../schemas/scenario.schema.json
# Gierlak (2021), Assumption 6 and Theorem 1: the adaptive law (38)-(39) from estimates 50 % off,
# p_hat(0) = 0.5 x Table A1's p1..p13 (and the compliance entries p_i P_e at zero, K_e unknown),
# instead of the identified arm of gierlak2021_depression. Everything else is that scenario.
extends: gierlak2021_depression
name: gierlak2021_adaptation_half
description: Adaptation from estimates 50 % below Table A1 over the depression (Gierlak 2021, (38)-(39)).
overrides:
  - controller.stack.levels[0].tasks[0].estimate_scale=0.5   # p_hat(0) = 0.5 p [-]
