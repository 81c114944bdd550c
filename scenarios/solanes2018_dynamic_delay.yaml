# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 6.5: the dynamic experiment of solanes2018_dynamic (moving, tilting,
# softening target, obstacles from 40 s) on the plant of the 6.4 study: a one-sample (20 ms)
# delay of the force reading, the paper's mu_in = 0.02, eq. (21) relaxed to 3 steps (the reasons
# are in solanes2018_asg_delay).
#
# The obstacles come up at 44.5 s instead of 40 s, and the run lasts 65 s: at 40 s the tool is
# next to the plate's edge, so a plate appearing there overlaps the tool and pushes it with 41 N
# at once (an obstacle slid in by hand does not appear inside the tool); at 44.5 s the tool is
# at the start of a lap, clear of both, and meets them at the mid-point (49 s) and the lowest
# point (51.5 s), the plate again at 59 s, with time left to recover the path after it.
extends: solanes2018_dynamic
name: solanes2018_dynamic_delay
description: the dynamic experiment with a one-sample force delay (Solanes 6.5).
duration: 65.0                   # [s]
plant:
  sensor: {cutoff_hz: 73.0, delay_samples: 1}   # [Hz], [controller samples]
controller:
  updaters:
    - {type: switching_gain, task: force_equality, mu: 0.02, relaxation: 3}      # eq. 21 [1/s]
    - {type: inequality_switching_gain, task: force_limit, mu: 0.02, step: gain}  # eq. 22 [1/s]
overrides:
  - plant.obstacles[0].appear_at=44.5   # [s]
  - plant.obstacles[1].appear_at=44.5   # [s] (gone again at 55 s)
