# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.4: CAC with the Jacobian error of solanes2018_asmc_jacobian_error
# (the same sign pattern, the same plant profile); lateral forces not fed back, as in the paper.
# The z row carries the re-tune of 7.1 on the profile (solanes2018_cac_profile); the 7.4 study
# runs solanes2018_cac_jacobian_pressed (pressed from the start, the z row at the split's margin).
extends: solanes2018_asmc_jacobian_error
name: solanes2018_cac_jacobian_error
description: CAC with a 5 % Jacobian error, no obstacles (Solanes 7.4).
controller:
  stack: solanes2018_cac
  updaters: []
overrides:
  - controller.stack.levels[0].tasks[0].use_lateral_forces=false
  - controller.stack.levels[0].tasks[0].mass=[37, 37, 66.7, 1, 1, 1]           # M_d [kg, kg m^2]
  - controller.stack.levels[0].tasks[0].damping=[187, 187, 333.5, 5, 5, 5]     # C_d [N s/m, N m s/rad]
