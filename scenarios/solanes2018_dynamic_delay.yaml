# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 6.5: the dynamic experiment of solanes2018_dynamic (moving, tilting,
# softening target, obstacles from 40 s) on the plant of the 6.4 study: a one-sample (20 ms)
# delay of the force reading, the paper's mu_in = 0.02, eq. (21) relaxed to 3 steps (the reasons
# are in solanes2018_asg_delay).
extends: solanes2018_dynamic
name: solanes2018_dynamic_delay
description: the dynamic experiment with a one-sample force delay (Solanes 6.5).
plant:
  sensor: {cutoff_hz: 73.0, delay_samples: 1}   # [Hz], [controller samples]
controller:
  updaters:
    - {type: switching_gain, task: force_equality, mu: 0.02, relaxation: 3}      # eq. 21 [1/s]
    - {type: inequality_switching_gain, task: force_limit, mu: 0.02, step: gain}  # eq. 22 [1/s]
