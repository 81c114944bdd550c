# yaml-language-server: $schema=../schemas/scenario.schema.json
# Gierlak (2021), Section 5 with a tilted patch instead of the depression: on the footprint of
# the depression of gierlak2021_depression the surface is a plane of slope 0.015 m/m rising
# along the chord (wbc.sim.surface.DefectSpec, kind tilt), so while the tip crosses it (about
# t = 30 s to 45 s) the surface under it goes from about +0.5 mm through 0 to -0.5 mm and back
# to the nominal plane: an inaccurately described surface whose error changes along the path.
# Quasi-statically (10) with s_n = 0 gives, at each point, the tip's deviation
# delta = K_e h / (K_e + w_delta) and F_en - F_end = w_delta K_e h / (K_e + w_delta) for the
# height h [m] under the tip.
extends: gierlak2021_depression
name: gierlak2021_tilt
description: Cooperative position/force control over a tilted patch (slope 0.015, Gierlak 2021, Section 5).
plant:
  surface:
    defects:
      - kind: tilt
        center: [0.32648, 0.09759]   # [m] surface frame = world xy, as the depression
        direction: -3.03319          # [rad] along the chord between the path at 30 s and 45 s
        length: 0.2                  # [m]
        width: 0.06                  # [m]
        slope: 0.015                 # [m/m] rise per metre along `direction`
        flank: 0.01                  # [m]
