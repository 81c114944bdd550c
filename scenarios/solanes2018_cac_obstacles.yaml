# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.2: classical admittance control (CAC, Section 5 and 7.1 gains) on the
# obstacles of solanes2018_asmc_obstacles; F_x, F_y are fed back ("soft obstacles").
extends: solanes2018_asmc_obstacles
name: solanes2018_cac_obstacles
description: CAC with obstacles coming up along the path (Solanes 7.2).
controller:
  stack: solanes2018_cac
  updaters: []
