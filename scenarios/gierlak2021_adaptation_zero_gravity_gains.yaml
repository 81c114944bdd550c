# yaml-language-server: $schema=../schemas/scenario.schema.json
# Gierlak (2021), (38)-(39) from zero estimates, as gierlak2021_adaptation_zero, but with the
# adaptation gains of the gravity parameters p1, p2 of p_tau (A28) 1e5 times those chosen for
# the unreadable entries of (A30) (wbc.papers.gierlak2021.parameter_adaptation.GAMMA_TAU_A30): 6.5 and 18
# kg^2 m^2 / (N m) instead of 6.5e-5 and 1.8e-4, their P_e columns likewise. Everything else is
# (A30) and (A31) as in the other scenarios.
#
# Why: with the default choice the tangential gravity load at point D (about 6.9 N at the start
# pose) is learnt by the friction columns p8..p13, whose gains are the paper's and 1e4 to 1e8
# times larger, and the run diverges once joints 2 and 3 reverse (README, Fidelity). This
# scenario tests whether faster gravity entries alone make the tangential channel converge.
extends: gierlak2021_adaptation_zero
name: gierlak2021_adaptation_zero_gravity_gains
description: Adaptation from zero with fast gravity gains for p1, p2 of (A30) (Gierlak 2021).
controller:
  updaters:
    - type: parameter_adaptation
      task: cooperative_force
      k_tau: 0.01                    # [-], Table A3
      k_n: 0.01                      # [-], Table A3
      gamma_tau: [6.5, 6.5e-4, 18.0, 1.8e-3, 1.13, 1.13e-9, 0.64, 6.4e-10, 11.4, 0.113, 1.13e-9,
                  1.3, 6.5e-10, 5300.0, 520.0, 520.0, 190.0, 18.2, 18.3]   # (A30), p1, p2 x 1e5
