# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.4: CAC with the Jacobian error of solanes2018_asmc_jacobian_error
# (the same sign pattern); lateral forces not fed back, as in the paper.
extends: solanes2018_asmc_jacobian_error
name: solanes2018_cac_jacobian_error
description: CAC with a 5 % Jacobian error, no obstacles (Solanes 7.4).
controller:
  stack: solanes2018_cac
  updaters: []
overrides:
  - controller.stack.levels[0].tasks[0].use_lateral_forces=false
