# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.4: the CAC of solanes2018_cac_jacobian_error pressed on the target from
# the start, as solanes2018_asmc_jacobian_pressed (the same surface and metrics windows: see
# there why); lateral forces not fed back, as in the paper.
#
# The z row is set from the claim, not from 7.1: the paper's split (stable at 4 %, unstable at
# 5 %) is a gain margin. A controller Jacobian (1 - j_e) J_n makes the 20 kN/m target look
# G = 1 / (1 - j_e) times stiffer to the z row (1.042 at 4 %, 1.053 at 5 %), so the row is tuned
# along the paper's C_d / M_d = 5 1/s until its largest stable target stiffness is 1 / (1 - 0.045)
# = 1.047 K_e, between the two (wbc.papers.solanes2018.cac.scale_for_stiffness_margin on this
# plant): M_d = 59.7 kg, C_d = 298.5 N s/m (largest stable stiffness 1.0475 K_e, spectral radius
# 0.9976 per period without error). The 7.1 re-tune (M_d = 66.7 kg, solanes2018_cac_profile)
# keeps a 16 % margin and tips only beyond 15 % on the uniform error. At the margin the loop
# grows or decays slowly: at 5 % uniform the radius is 1.0001, an e-folding time of 220 s.
extends: solanes2018_cac_jacobian_error
name: solanes2018_cac_jacobian_pressed
description: CAC with a 5 % Jacobian error, pressed from the start, z row at the 4-5 % margin (Solanes 7.4).
plant:
  surface:
    position: [0.0, 0.0, 0.384235]   # [m] as solanes2018_asmc_jacobian_pressed: 15 N at the start
metrics:
  contact_start: 0.0             # [s] no approach: the force metrics count the whole run
overrides:
  - controller.stack.levels[0].tasks[0].mass=[37, 37, 59.7, 1, 1, 1]           # M_d [kg, kg m^2]; see above
  - controller.stack.levels[0].tasks[0].damping=[187, 187, 298.5, 5, 5, 5]     # C_d [N s/m, N m s/rad]
