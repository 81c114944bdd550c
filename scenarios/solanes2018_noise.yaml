# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.5: the ASMC with noise on the force reading. As solanes2018_asg_delay
# (obstacle at the mid-point, one-sample delay, mu_in = 0.02), the inequality gain starting at
# the paper's 0.138 m/s^2 (W_in = 2.3), plus white noise on every wrench sample the controller
# reads: 0.1 N on each force and 2 N mm on each torque (standard deviations, a few counts of a
# Nano25's resolution after its 73 Hz filter). 7.5 says the sliding mode's chattering is the
# method's limitation, with force peaks of about 10 N (sigma_eq,z) and 400 N mm (alpha, beta),
# and that a continuous law with large gains switches alike under noise. The benchmark also runs
# it with 0.5 N / 10 N mm and without noise (wbc study run solanes2018_noise).
# The face presses a sheet through a 270 kN/m local layer, as on the plant profile
# (solanes2018_profile says why): a rotational stiffness of 41.6 N m/rad instead of the Winkler
# face's 3.1 N m/rad, whose torque peaks (57-73 N mm over 20 s) were 6-7 times below the
# paper's 400 N mm.
# Eq. (21) is read as the pseudo-code writes it (`step: weight`, no relaxation), as on every
# Section 7 scenario (solanes2018_profile says why); eq. (22) is solanes2018_asg_delay's.
extends: solanes2018_asg_delay
name: solanes2018_noise
description: ASMC with sensor noise, obstacle at the mid-point (Solanes 7.5).
duration: 40.0                   # [s] three laps after the approach
plant:
  surface: {local_stiffness: 270000.0}   # [N/m] k_l under the face (see above)
  sensor: {cutoff_hz: 73.0, delay_samples: 1, noise_std_force: 0.1, noise_std_torque: 0.002}
controller:
  updaters:
    - {type: switching_gain, task: force_equality, mu: 0.02, step: weight}        # eq. 21 [1/s]
    - {type: inequality_switching_gain, task: force_limit, mu: 0.02, step: gain}  # eq. 22 [1/s]
overrides:
  - controller.stack.levels[0].tasks[1].gains=[2.3, 2.3]
