# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 6.4 (FSG side): as solanes2018_asg_delay (one-sample force delay, obstacle
# at the mid-point) but the inequality gain stays at u_x+ = u_y+ = 0.069 m/s^2: no eq. 22.
extends: solanes2018_asg_delay
name: solanes2018_fsg_delay
description: FSG 0.069 with a one-sample force delay (Solanes 6.4).
controller:
  updaters:
    - {type: switching_gain, task: force_equality, mu: 0.02, relaxation: 3}  # eq. 21; no 22
