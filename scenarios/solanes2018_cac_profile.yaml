# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.1: the classical admittance control (CAC) re-tuned on the plant profile
# of the paper's robot (solanes2018_profile), the way 7.1 tuned it: "the fastest response, i.e.
# lowest settling time and highest gain, without compromising the system stability".
#
# The tuning (wbc study run solanes2018_cac_tune; the model is
# wbc.papers.solanes2018.cac, the one-axis discrete loop of the z row at T_s = 20 ms):
# - the row at the edge is z (F_z against the 20 kN/m target); x, y (K_d = 250 N/m, no contact
#   along them) and the torque rows (1 kg m^2, 5 N m s/rad against the face's 3 N m/rad) are
#   far from it and keep the paper's values;
# - along the paper's own ratio C_d / M_d = 5 1/s, the gain 1 / M_d is raised until the loop
#   keeps just the margin the paper's gains (M_d = 48 kg, C_d = 240 N s/m) have on the plant eq.
#   (5) assumes (the acceleration achieved, same target, sensor and period): spectral radius
#   0.9925 per period, the largest stable target stiffness 1.16 times the target's;
# - on the profile the paper's gains are unstable (radius 1.009); the re-tuned z row is
#   M_d = 66.7 kg, C_d = 333.5 N s/m (radius 0.9925). The loop's stability edge along that
#   line is M_d = 56.8 kg (radius 1).
# No obstacles and no lateral force feedback (7.3, 7.4 leave F_x, F_y out).
extends: solanes2018_profile
name: solanes2018_cac_profile
description: CAC re-tuned on the Solanes plant profile (7.1), no obstacles.
duration: 25.0
plant:
  obstacles: []
controller:
  stack: solanes2018_cac
  updaters: []
overrides:
  - controller.stack.levels[0].tasks[0].use_lateral_forces=false
  - controller.stack.levels[0].tasks[0].mass=[37, 37, 66.7, 1, 1, 1]           # M_d [kg, kg m^2]
  - controller.stack.levels[0].tasks[0].damping=[187, 187, 333.5, 5, 5, 5]     # C_d [N s/m, N m s/rad]
metrics:
  lateral_limit: 20.0            # [N]
