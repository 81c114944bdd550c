# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.3: no obstacles; the target is moved and tilted by hand while the tool
# follows the circle. Compare with solanes2018_cac_target_motion. On the plant profile of the
# paper's robot (solanes2018_profile).
extends: solanes2018_profile
name: solanes2018_asmc_target_motion
description: ASMC with target motion and tilt, no obstacles (Solanes 7.3).
duration: 40.0
plant:
  obstacles: []
  surface:
    translation_schedule:        # [m] offset in world
      - {t: 6.0, value: [0.0, 0.0, 0.0]}
      - {t: 12.0, value: [0.0, 0.0, 0.004]}
    tilt_schedule:               # [rad] roll, pitch, yaw offsets: 10 deg about x, then about y
      - {t: 12.0, value: [0.0, 0.0, 0.0]}
      - {t: 16.0, value: [0.1745, 0.0, 0.0]}
      - {t: 24.0, value: [0.1745, 0.0, 0.0]}
      - {t: 28.0, value: [0.0, 0.1745, 0.0]}
      - {t: 36.0, value: [0.0, 0.1745, 0.0]}
metrics:
  lateral_limit: 20.0            # [N]
