# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 6.3: obstacle at the mid-point, initial inequality gain
# u_x+(0) = u_y+(0) = 0.225 m/s^2 (W_in = 3.75, u+ = 0.06), the paper's mu_in = 0.02 and the
# one-sample force delay of solanes2018_asg_delay (the reasons are there). The paper's three
# initial values 0.165, 0.225 and 0.069 should converge to one value, about 0.138 m/s^2.
# Two changes from solanes2018_asg_delay, for 6.3 only:
# - eq. (22) relaxed (relaxation: 2, the paper's remark after eq. 22: "two or three" steps). With
#   the delay every violation lasts at least two samples, and eq. (22) as written (relaxation 1)
#   moves the gain by L - 2 steps over a violation of L samples: neutral at L = 2, so a gain that
#   ends its violations in two samples never falls and the high starts stay where they are. With
#   relaxation r by max(0, L - r) - 1 steps. 2 rather than 3 from measurement (plate
#   below, 600 s): with 3 the run from 0.069 tipped over the plate's edge at 130 s, with 2 the
#   three runs completed;
# - the plate's lateral stiffness 1000 N/m instead of 2000 (plate, sheet and arm in series; 20 N
#   is 20 mm of push, the band T_s u_x+ K = 0.02 * 0.138 * 1000 = 2.8 N): at 2000 N/m the relaxed
#   runs tipped the tool over the plate's edge (from 0.069 the wrist diverged at 29.5 s, from
#   0.225 a lateral-force stop at 19.5 s). Moving the path (the edge 20 or 10 mm inside it
#   instead of 30) or a 30 mm tall plate did not stop the tipping within 40-60 s; 1000 N/m did
#   for 600 s (largest pitch 0.24 rad from 0.069, below 0.09 rad from the other two). The relaxed
#   law keeps lowering the gains, and below about 0.05 m/s^2 the tool tips at the edge again
#   (1500-s runs end at 640-1160 s); at 500 N/m later (1540-2830 s), with the gains still falling.
# 75 s here (seven laps, as the other 6.x scenarios; the replay of a bundled run stays small):
# with T_s mu_in = 4e-4 m/s^2 per step the gains need over a hundred laps, so
# wbc study run solanes2018_gain_convergence runs them longer and says how many laps the measured
# rates need. The pseudo-code's step (1/u+ = 17 times slower) is the override
# controller.updaters[1].step=weight (the study runs both).
extends: solanes2018_asg_delay
name: solanes2018_initial_gain_0225_delay
description: ASG from 0.225, mu_in = 0.02, one-sample force delay, eq. 22 relaxed (Solanes 6.3).
duration: 75.0                   # [s]
overrides:
  - controller.stack.levels[0].tasks[1].gains=[3.75, 3.75]
  - controller.updaters[1].relaxation=2      # eq. 22 relaxed (above)
  - plant.obstacles[0].stiffness=1000.0      # [N/m] the plate's lateral stiffness (above)
