# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.2: ASMC with obstacles coming up along the path (the paper's "random
# dynamic obstacles": here a plate at the mid-point from 12 s and a block at the lowest point of
# the circle from 25 s). Compare with solanes2018_cac_obstacles.
extends: solanes2018_obstacle_midpoint
name: solanes2018_asmc_obstacles
description: ASMC with obstacles coming up along the path (Solanes 7.2).
duration: 40.0
plant:
  obstacles:
    - name: plate
      center: [0.1638, 0.0]      # [m] edge at x = 0.2788
      size: [0.230, 0.300]       # [m]
      height: 0.010              # [m]
      stiffness: 2000.0          # [N/m]
      appear_at: 12.0            # [s]
    - name: block
      center: [0.3503, -0.135]   # [m] edge at y = -0.085
      size: [0.160, 0.100]       # [m]
      height: 0.010              # [m]
      stiffness: 2000.0          # [N/m]
      appear_at: 25.0            # [s]
metrics:
  lateral_limit: 20.0            # [N] the same F_max for both controllers
