# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.3 and Fig. 12: "using just a point as reference and changing the target
# orientation faster than in the previous case". The tool holds the home point (a fixed pose
# reference) pressing 15 N while the target turns by 10 deg about world x, back, then about y
# and back, each turn in 0.5 s (0.35 rad/s; the turns of solanes2018_asmc_target_motion take
# 4 s). The surface frame sits under the tool so that a turn tilts the target under the tool
# without lifting it. Compare with solanes2018_cac_point_reorient; the measure is how fast the
# tool's face comes back parallel to the target (wbc study run solanes2018_reorient). On the
# plant profile of the paper's robot.
extends: solanes2018_profile
name: solanes2018_asmc_point_reorient
description: ASMC holding a point while the target re-orients fast (Solanes 7.3, Fig. 12).
duration: 16.0
plant:
  obstacles: []
  surface:
    position: [0.4303, 0.0, 0.380]   # [m] under the home tool point
    tilt_schedule:                   # [rad] roll, pitch offsets
      - {t: 4.0, value: [0.0, 0.0, 0.0]}
      - {t: 4.5, value: [0.1745, 0.0, 0.0]}
      - {t: 7.0, value: [0.1745, 0.0, 0.0]}
      - {t: 7.5, value: [0.0, 0.0, 0.0]}
      - {t: 10.0, value: [0.0, 0.0, 0.0]}
      - {t: 10.5, value: [0.0, 0.1745, 0.0]}
      - {t: 13.0, value: [0.0, 0.1745, 0.0]}
      - {t: 13.5, value: [0.0, 0.0, 0.0]}
overrides:
  - "references.path={type: fixed}"   # the home tool pose
metrics:
  tracking_start: 3.0                # [s]
  lateral_limit: 20.0                # [N]
