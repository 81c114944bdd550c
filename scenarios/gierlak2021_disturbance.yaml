# yaml-language-server: $schema=../schemas/scenario.schema.json
# Gierlak (2021), Assumption 2 and (34)-(35): a bounded disturbance Psi (A1: Psi = J^-T xi, xi
# joint torques) rejected by the robust term. The plant adds xi_j = a sin(2 pi f t + phi_j) to
# every joint (a = 0.005 N m, f = 0.5 Hz, phases from the seed). Along the path
# ||J^-T|| ||xi|| keeps ||Psi_tau|| below about 0.07 N and |Psi_n| below about 0.02 N, so the
# robust gains here, K_tau = 0.2 N and K_n = 0.05 N, satisfy Assumption 4 (K > b); Table A3's
# K_tau = 1e-4 N and K_n = 1e-5 N would only cover disturbances below those values. The signum
# of (34)-(35) is smoothed (Remark 1) over widths whose slopes K / epsilon (20 kg/s and 0.01 s)
# stay within an order of magnitude of K_D (Table A3), so the 1 kHz loop does not chatter;
# inside the band the quasi-static bounds are |s_n| <= epsilon_n atanh(b_n / K_n) and
# ||s_tau|| <= epsilon_tau b_tau / sqrt(K_tau^2 - b_tau^2). gierlak2021_disturbance_no_robust is
# the same run with K_tau = K_n = 0. The surface has no defect; the run ends at 30 s.
extends: gierlak2021_depression
name: gierlak2021_disturbance
description: Bounded joint-torque disturbance Psi rejected by the robust term (Gierlak 2021, Assumption 2, (34)-(35)).
duration: 30.0                       # [s]
plant:
  surface:
    defects: []
  disturbance: {amplitude: 0.005, frequency: 0.5}   # [N m], [Hz]
overrides:
  - controller.stack.levels[0].tasks[0].robust_tangential=0.2        # K_tau [N]
  - controller.stack.levels[0].tasks[0].robust_width_tangential=0.01  # epsilon_tau [m/s]
  - controller.stack.levels[0].tasks[0].robust_normal=0.05           # K_n [N]
  - controller.stack.levels[0].tasks[0].robust_width_normal=5.0      # epsilon_n [N/s]
