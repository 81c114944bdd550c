# yaml-language-server: $schema=../schemas/scenario.schema.json
# Gierlak (2021), (38)-(39) from estimates 50 % off (as gierlak2021_adaptation_half) with the nine
# entries of (A30) that the text does not show read as 1000 times the gains chosen for them, the
# reading of gierlak2021_adaptation_zero_gamma_ratio (the readable tail of (A30) is 1000 times
# (A31) for p9, p10, p12 and p13): Gamma_tau = 1000 Gamma_n from a start that knows half of each
# parameter. Everything else is (A30), (A31) and Table A3 as in the other scenarios.
extends: gierlak2021_adaptation_half
name: gierlak2021_adaptation_half_gamma_ratio
description: Adaptation from 50 % off with the unreadable head of (A30) read as 1000 times (A31) (Gierlak 2021).
controller:
  updaters:
    - type: parameter_adaptation
      task: cooperative_force
      k_tau: 0.01                    # [-], Table A3
      k_n: 0.01                      # [-], Table A3
      gamma_tau: [6.5e-2, 6.5e-6, 0.18, 1.8e-5, 1130.0, 1.13e-6, 640.0, 6.4e-7, 11400.0, 0.113,
                  1.13e-9, 1.3, 6.5e-10, 5300.0, 520.0, 520.0, 190.0, 18.2, 18.3]   # (A30): head x 1e3
