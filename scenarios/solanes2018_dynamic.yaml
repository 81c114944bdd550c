# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 6.5: a dynamic experiment. The target is moved and tilted by hand, lifted
# off the table for a while (much softer: it bends with no support) and obstacles come up along
# the path. Times are compressed from the paper's 200 s to 60 s.
#
# - 8-14 s: the target slides 20 mm along world x and rises 3 mm (translation_schedule);
# - 14-20 s: it tilts by 0.1 rad (5.7 deg) about world x, then back to level by 34 s;
# - 22-38 s: lifted off the table, its stiffness drops from 20000 to 4000 N/m and, held by
#   hand, it sways 10 mm up and down at 0.67 Hz (the adaptive u_z+ must rise to keep 15 N);
# - obstacles come up once the target is back on the table: a plate at the mid-point and a block
#   at the lowest point of the circle from 40 s, the block gone again at 55 s. (On the soft,
#   lifted target the obstacle's push on the tool's side tilts the tool until it tips over the
#   edge: the flat face's restoring moment scales with K_e.)
extends: solanes2018_obstacle_midpoint
name: solanes2018_dynamic
description: ASMC with a moving, tilting, softening target and appearing obstacles (Solanes 6.5).
duration: 60.0                   # [s]
plant:
  surface:
    translation_schedule:        # [m] offset in world; 23-37 s: held by hand, it sways
      # 10 mm up and down at 0.67 Hz (sampled every 0.125 s)
      - {t: 8.0, value: [0.0, 0.0, 0.0]}
      - {t: 14.0, value: [0.020, 0.0, 0.003]}
      - {t: 23.000, value: [0.020, 0.0, 0.003000]}
      - {t: 23.125, value: [0.020, 0.0, 0.008000]}
      - {t: 23.250, value: [0.020, 0.0, 0.011660]}
      - {t: 23.375, value: [0.020, 0.0, 0.013000]}
      - {t: 23.500, value: [0.020, 0.0, 0.011660]}
      - {t: 23.625, value: [0.020, 0.0, 0.008000]}
      - {t: 23.750, value: [0.020, 0.0, 0.003000]}
      - {t: 23.875, value: [0.020, 0.0, -0.002000]}
      - {t: 24.000, value: [0.020, 0.0, -0.005660]}
      - {t: 24.125, value: [0.020, 0.0, -0.007000]}
      - {t: 24.250, value: [0.020, 0.0, -0.005660]}
      - {t: 24.375, value: [0.020, 0.0, -0.002000]}
      - {t: 24.500, value: [0.020, 0.0, 0.003000]}
      - {t: 24.625, value: [0.020, 0.0, 0.008000]}
      - {t: 24.750, value: [0.020, 0.0, 0.011660]}
      - {t: 24.875, value: [0.020, 0.0, 0.013000]}
      - {t: 25.000, value: [0.020, 0.0, 0.011660]}
      - {t: 25.125, value: [0.020, 0.0, 0.008000]}
      - {t: 25.250, value: [0.020, 0.0, 0.003000]}
      - {t: 25.375, value: [0.020, 0.0, -0.002000]}
      - {t: 25.500, value: [0.020, 0.0, -0.005660]}
      - {t: 25.625, value: [0.020, 0.0, -0.007000]}
      - {t: 25.750, value: [0.020, 0.0, -0.005660]}
      - {t: 25.875, value: [0.020, 0.0, -0.002000]}
      - {t: 26.000, value: [0.020, 0.0, 0.003000]}
      - {t: 26.125, value: [0.020, 0.0, 0.008000]}
      - {t: 26.250, value: [0.020, 0.0, 0.011660]}
      - {t: 26.375, value: [0.020, 0.0, 0.013000]}
      - {t: 26.500, value: [0.020, 0.0, 0.011660]}
      - {t: 26.625, value: [0.020, 0.0, 0.008000]}
      - {t: 26.750, value: [0.020, 0.0, 0.003000]}
      - {t: 26.875, value: [0.020, 0.0, -0.002000]}
      - {t: 27.000, value: [0.020, 0.0, -0.005660]}
      - {t: 27.125, value: [0.020, 0.0, -0.007000]}
      - {t: 27.250, value: [0.020, 0.0, -0.005660]}
      - {t: 27.375, value: [0.020, 0.0, -0.002000]}
      - {t: 27.500, value: [0.020, 0.0, 0.003000]}
      - {t: 27.625, value: [0.020, 0.0, 0.008000]}
      - {t: 27.750, value: [0.020, 0.0, 0.011660]}
      - {t: 27.875, value: [0.020, 0.0, 0.013000]}
      - {t: 28.000, value: [0.020, 0.0, 0.011660]}
      - {t: 28.125, value: [0.020, 0.0, 0.008000]}
      - {t: 28.250, value: [0.020, 0.0, 0.003000]}
      - {t: 28.375, value: [0.020, 0.0, -0.002000]}
      - {t: 28.500, value: [0.020, 0.0, -0.005660]}
      - {t: 28.625, value: [0.020, 0.0, -0.007000]}
      - {t: 28.750, value: [0.020, 0.0, -0.005660]}
      - {t: 28.875, value: [0.020, 0.0, -0.002000]}
      - {t: 29.000, value: [0.020, 0.0, 0.003000]}
      - {t: 29.125, value: [0.020, 0.0, 0.008000]}
      - {t: 29.250, value: [0.020, 0.0, 0.011660]}
      - {t: 29.375, value: [0.020, 0.0, 0.013000]}
      - {t: 29.500, value: [0.020, 0.0, 0.011660]}
      - {t: 29.625, value: [0.020, 0.0, 0.008000]}
      - {t: 29.750, value: [0.020, 0.0, 0.003000]}
      - {t: 29.875, value: [0.020, 0.0, -0.002000]}
      - {t: 30.000, value: [0.020, 0.0, -0.005660]}
      - {t: 30.125, value: [0.020, 0.0, -0.007000]}
      - {t: 30.250, value: [0.020, 0.0, -0.005660]}
      - {t: 30.375, value: [0.020, 0.0, -0.002000]}
      - {t: 30.500, value: [0.020, 0.0, 0.003000]}
      - {t: 30.625, value: [0.020, 0.0, 0.008000]}
      - {t: 30.750, value: [0.020, 0.0, 0.011660]}
      - {t: 30.875, value: [0.020, 0.0, 0.013000]}
      - {t: 31.000, value: [0.020, 0.0, 0.011660]}
      - {t: 31.125, value: [0.020, 0.0, 0.008000]}
      - {t: 31.250, value: [0.020, 0.0, 0.003000]}
      - {t: 31.375, value: [0.020, 0.0, -0.002000]}
      - {t: 31.500, value: [0.020, 0.0, -0.005660]}
      - {t: 31.625, value: [0.020, 0.0, -0.007000]}
      - {t: 31.750, value: [0.020, 0.0, -0.005660]}
      - {t: 31.875, value: [0.020, 0.0, -0.002000]}
      - {t: 32.000, value: [0.020, 0.0, 0.003000]}
      - {t: 32.125, value: [0.020, 0.0, 0.008000]}
      - {t: 32.250, value: [0.020, 0.0, 0.011660]}
      - {t: 32.375, value: [0.020, 0.0, 0.013000]}
      - {t: 32.500, value: [0.020, 0.0, 0.011660]}
      - {t: 32.625, value: [0.020, 0.0, 0.008000]}
      - {t: 32.750, value: [0.020, 0.0, 0.003000]}
      - {t: 32.875, value: [0.020, 0.0, -0.002000]}
      - {t: 33.000, value: [0.020, 0.0, -0.005660]}
      - {t: 33.125, value: [0.020, 0.0, -0.007000]}
      - {t: 33.250, value: [0.020, 0.0, -0.005660]}
      - {t: 33.375, value: [0.020, 0.0, -0.002000]}
      - {t: 33.500, value: [0.020, 0.0, 0.003000]}
      - {t: 33.625, value: [0.020, 0.0, 0.008000]}
      - {t: 33.750, value: [0.020, 0.0, 0.011660]}
      - {t: 33.875, value: [0.020, 0.0, 0.013000]}
      - {t: 34.000, value: [0.020, 0.0, 0.011660]}
      - {t: 34.125, value: [0.020, 0.0, 0.008000]}
      - {t: 34.250, value: [0.020, 0.0, 0.003000]}
      - {t: 34.375, value: [0.020, 0.0, -0.002000]}
      - {t: 34.500, value: [0.020, 0.0, -0.005660]}
      - {t: 34.625, value: [0.020, 0.0, -0.007000]}
      - {t: 34.750, value: [0.020, 0.0, -0.005660]}
      - {t: 34.875, value: [0.020, 0.0, -0.002000]}
      - {t: 35.000, value: [0.020, 0.0, 0.003000]}
      - {t: 35.125, value: [0.020, 0.0, 0.008000]}
      - {t: 35.250, value: [0.020, 0.0, 0.011660]}
      - {t: 35.375, value: [0.020, 0.0, 0.013000]}
      - {t: 35.500, value: [0.020, 0.0, 0.011660]}
      - {t: 35.625, value: [0.020, 0.0, 0.008000]}
      - {t: 35.750, value: [0.020, 0.0, 0.003000]}
      - {t: 35.875, value: [0.020, 0.0, -0.002000]}
      - {t: 36.000, value: [0.020, 0.0, -0.005660]}
      - {t: 36.125, value: [0.020, 0.0, -0.007000]}
      - {t: 36.250, value: [0.020, 0.0, -0.005660]}
      - {t: 36.375, value: [0.020, 0.0, -0.002000]}
      - {t: 36.500, value: [0.020, 0.0, 0.003000]}
      - {t: 36.625, value: [0.020, 0.0, 0.008000]}
      - {t: 36.750, value: [0.020, 0.0, 0.011660]}
      - {t: 36.875, value: [0.020, 0.0, 0.013000]}
      - {t: 37.000, value: [0.020, 0.0, 0.011660]}
    tilt_schedule:               # [rad] roll, pitch, yaw offsets
      - {t: 14.0, value: [0.0, 0.0, 0.0]}
      - {t: 20.0, value: [0.1, 0.0, 0.0]}
      - {t: 30.0, value: [0.1, 0.0, 0.0]}
      - {t: 34.0, value: [0.0, 0.0, 0.0]}
    stiffness_schedule:          # [N/m] lifted off the table from 22 s to 38 s
      - {t: 22.0, value: 20000.0}
      - {t: 23.0, value: 4000.0}
      - {t: 37.0, value: 4000.0}
      - {t: 38.0, value: 20000.0}
  obstacles:
    - name: plate
      center: [0.1638, 0.0]      # [m] edge at x = 0.2788 (mid-point, as in 6.2 case A)
      size: [0.230, 0.300]       # [m]
      height: 0.010              # [m]
      stiffness: 2000.0          # [N/m]
      appear_at: 40.0            # [s]
    - name: block
      center: [0.3503, -0.135]   # [m] edge at y = -0.085 (lowest point of the circle)
      size: [0.160, 0.100]       # [m]
      height: 0.010              # [m]
      stiffness: 2000.0          # [N/m]
      appear_at: 40.0            # [s]
      disappear_at: 55.0         # [s]
