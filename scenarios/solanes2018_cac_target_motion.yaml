# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.3: CAC on the target motion of solanes2018_asmc_target_motion; as in
# the paper the lateral forces are not fed back, so that they do not degrade the tracking. The
# z row carries the re-tune of 7.1 on the plant profile (solanes2018_cac_profile).
extends: solanes2018_asmc_target_motion
name: solanes2018_cac_target_motion
description: CAC with target motion and tilt, no obstacles (Solanes 7.3).
controller:
  stack: solanes2018_cac
  updaters: []
overrides:
  - controller.stack.levels[0].tasks[0].use_lateral_forces=false
  - controller.stack.levels[0].tasks[0].mass=[37, 37, 66.7, 1, 1, 1]           # M_d [kg, kg m^2]
  - controller.stack.levels[0].tasks[0].damping=[187, 187, 333.5, 5, 5, 5]     # C_d [N s/m, N m s/rad]
