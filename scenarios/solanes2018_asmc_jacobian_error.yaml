# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.4: the controller's Jacobian has an elementwise signed error,
# J_n,e = J_n + j_e * S o J_n with a fixed random sign pattern S; the paper tried 0 / 4 / 5 / 15 %.
# Vary it with --set plant.model_error.jacobian_error=0.15 and the pattern with
# --set plant.model_error.jacobian_sign_seed=N, or every entry (1 - j_e) with
# --set plant.model_error.jacobian_error_pattern=uniform (the study over 20 patterns and the
# uniform error, pressed on the target from the start: solanes2018_asmc_jacobian_pressed,
# wbc study run solanes2018_jacobian_error). No obstacles. On the plant profile
# of the paper's robot (solanes2018_profile: the servo achieves eq. 5 under load).
extends: solanes2018_profile
name: solanes2018_asmc_jacobian_error
description: ASMC with a 5 % Jacobian error, no obstacles (Solanes 7.4).
duration: 25.0
plant:
  obstacles: []
  model_error:
    jacobian_error: 0.05         # j_e [-]
    jacobian_sign_seed: 7
metrics:
  lateral_limit: 20.0            # [N]
