# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 6.2 case B: the same plate at three quarters of the lap (the lowest point
# of the circle, (0.3503, -0.08) m, reached 7.5 s into each lap), its edge 30 mm inside the path
# as in case A, so the obstacle pushes along the tool's Y axis and F_y is limited.
extends: solanes2018_obstacle_midpoint
name: solanes2018_obstacle_three_quarters
description: ASMC on the panda, obstacle at three quarters of the circle (Solanes 6.2 case B).
plant:
  obstacles:
    - name: plate
      center: [0.3503, -0.1865]  # [m] y span [-0.3015, -0.0715]: the tool is held at y >= -0.050
      size: [0.300, 0.230]       # [m]
      height: 0.010              # [m]
      stiffness: 2000.0          # [N/m]
