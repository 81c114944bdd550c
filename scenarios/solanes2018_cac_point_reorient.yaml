# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.3 and Fig. 12: CAC holding the point of solanes2018_asmc_point_reorient
# while the target re-orients fast; lateral forces not fed back (7.3); the z row re-tuned on the
# plant profile (solanes2018_cac_profile).
extends: solanes2018_asmc_point_reorient
name: solanes2018_cac_point_reorient
description: CAC holding a point while the target re-orients fast (Solanes 7.3, Fig. 12).
controller:
  stack: solanes2018_cac
  updaters: []
overrides:
  - controller.stack.levels[0].tasks[0].use_lateral_forces=false
  - controller.stack.levels[0].tasks[0].mass=[37, 37, 66.7, 1, 1, 1]           # M_d [kg, kg m^2]
  - controller.stack.levels[0].tasks[0].damping=[187, 187, 333.5, 5, 5, 5]     # C_d [N s/m, N m s/rad]
