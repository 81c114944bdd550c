# yaml-language-server: $schema=../schemas/scenario.schema.json
# Gierlak (2021), (38)-(39) from zero estimates, as gierlak2021_adaptation_zero, with the nine
# entries of (A30) that the text does not show (p1 ... p5 of p_tau (A28) and their P_e columns)
# read as 1000 times the gains chosen for them (wbc.papers.gierlak2021.parameter_adaptation.GAMMA_TAU_A30,
# which gives each the gain (A31) gives the same base parameter): the readable tail of (A30) is
# 1000 times (A31) for p9, p10, p12 and p13 (520 against 0.52, 18.2 and 18.3 against 0.018), so
# Gamma_tau = 1000 Gamma_n is the reading of the unreadable head most consistent with the text.
# It sits between the default choice (1 times: the run diverges once joints 2 and 3 reverse) and
# gierlak2021_adaptation_zero_gravity_gains (p1, p2 alone 1e5 times). Everything else is (A30),
# (A31) and Table A3 as in the other scenarios.
extends: gierlak2021_adaptation_zero
name: gierlak2021_adaptation_zero_gamma_ratio
description: Adaptation from zero with the unreadable head of (A30) read as 1000 times (A31) (Gierlak 2021).
controller:
  updaters:
    - type: parameter_adaptation
      task: cooperative_force
      k_tau: 0.01                    # [-], Table A3
      k_n: 0.01                      # [-], Table A3
      gamma_tau: [6.5e-2, 6.5e-6, 0.18, 1.8e-5, 1130.0, 1.13e-6, 640.0, 6.4e-7, 11400.0, 0.113,
                  1.13e-9, 1.3, 6.5e-10, 5300.0, 520.0, 520.0, 190.0, 18.2, 18.3]   # (A30): head x 1e3
