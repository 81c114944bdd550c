# yaml-language-server: $schema=../schemas/scenario.schema.json
# Gierlak (2021), Section 5 with the defect reversed: a 1 mm bump where the depression of
# gierlak2021_depression lies (the same footprint and flanks, crossed from about t = 30 s to
# t = 45 s). On the flat top, (10) with s_n = 0 and the surface F_en = K_e (c_n - c_n_nom - h)
# give delta = -K_e h / (K_e + w_delta) and F_en = F_end + w_delta K_e h / (K_e + w_delta):
# the tip rises 0.5 mm of the 1 mm and the force grows from 10 N to 15 N (w_delta = K_e).
extends: gierlak2021_depression
name: gierlak2021_bump
description: Cooperative position/force control over a 1 mm bump (Gierlak 2021, Section 5 reversed).
plant:
  surface:
    defects:
      - kind: bump
        center: [0.32648, 0.09759]   # [m] surface frame = world xy, as the depression
        direction: -3.03319          # [rad] along the chord between the path at 30 s and 45 s
        length: 0.2                  # [m]
        width: 0.06                  # [m]
        height: 0.001                # [m]
        flank: 0.01                  # [m]
