# yaml-language-server: $schema=../schemas/scenario.schema.json
# gierlak2021_disturbance with the robust term switched off (K_tau = K_n = 0 in (34)-(35)): the
# disturbance Psi is then opposed by the PD part K_D s and the adaptation alone.
extends: gierlak2021_disturbance
name: gierlak2021_disturbance_no_robust
description: The disturbance of gierlak2021_disturbance without the robust term (Gierlak 2021, (34)-(35) off).
overrides:
  - controller.stack.levels[0].tasks[0].robust_tangential=0.0        # K_tau [N]
  - controller.stack.levels[0].tasks[0].robust_normal=0.0            # K_n [N]
