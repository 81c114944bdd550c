# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.4 in contact from the start: solanes2018_asmc_jacobian_error with the
# target raised to the tool, so that the run starts at rest pressed with the reference force.
# From 3.5 mm above (the inherited start) the approach's impact dominates the force peaks
# (without error 80 N on the ASMC, 49 N on the CAC, before the circle starts) and comes within
# reach of the 100 N safety stop, which no metrics window can take back; on the CAC at the
# 7.4 margin (solanes2018_cac_jacobian_pressed, e-folding time 8 s) the oscillation it leaves
# rings on into the circle. 7.4's claim is about the circle.
# The circle still starts at 3 s, so every run first holds still in contact.
#
# The torque equalities' weights W_eq,alpha = W_eq,beta = 4 instead of 6.1's 16 (a choice, not
# the paper's value). Their switching, 16 u+ = 0.96 rad/s^2, is 48 times the z row's and leaks
# into the world's z through J J_e^+ once the Jacobian is off; eq. (17) asks each row's gain to
# beat what it receives from the rows it shares joints with. At 15 % the leak exceeds the z
# row's own switching on 15 of 20 sign patterns with 16 (wbc.papers.solanes2018.studies.fidelity
# jacobian_predictors), and 8 of the 20 runs lose contact or stop (6 safety stops). Measured over
# the 20 patterns at 15 %, 25 s (wbc study run solanes2018_jacobian_error --set errors=[0.15]
# --set asmc_alpha_beta_weight=W): W = 16 / 8 / 4 / 2 keep contact and limits in 12 / 19 / 20 /
# 20 runs; 4 is the smallest step down from the paper's that keeps all of them (the leak then
# above 1 on 2 patterns, at 1.1); it lowers the torque peaks of the run without error from
# 220-235 to 80-95 N mm.
extends: solanes2018_asmc_jacobian_error
name: solanes2018_asmc_jacobian_pressed
description: ASMC with a 5 % Jacobian error, pressed on the target from the start (Solanes 7.4).
plant:
  surface:
    position: [0.0, 0.0, 0.384235]   # [m] the tool's face at home (z = 0.383485) 0.75 mm deep: 15 N on 20 kN/m
metrics:
  contact_start: 0.0             # [s] no approach: the force metrics count the whole run
overrides:
  - controller.stack.levels[0].tasks[0].gains=[0.33, 4.0, 4.0]   # W_eq,z, W_eq,alpha, W_eq,beta [-]; see above
