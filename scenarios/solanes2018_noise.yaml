# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.5: the ASMC with noise on the force reading. As solanes2018_asg_delay
# (obstacle at the mid-point, one-sample delay, mu_in = 0.02), the inequality gain starting at
# the paper's 0.138 m/s^2 (W_in = 2.3), plus white noise on every wrench sample the controller
# reads: 0.1 N on each force and 2 N mm on each torque (standard deviations, a few counts of a
# Nano25's resolution after its 73 Hz filter). 7.5 says the sliding mode's chattering is the
# method's limitation, with force peaks of about 10 N (sigma_eq,z) and 400 N mm (alpha, beta),
# and that a continuous law with large gains switches alike under noise. The benchmark also runs
# it with 0.5 N / 10 N mm and without noise (benchmarks/solanes2018_gains.py --study noise).
# The torque peaks here stay well below the paper's 400 N mm: the face's rotational stiffness is
# the Winkler face's K_e a^2 / 12 = 20000 * 0.043^2 / 12 = 3.1 N m/rad, so the eq. (20) band
# T_s u_alpha+ k_rot = 0.02 * 0.96 * 3.1 = 59 N mm; the paper's 400 N mm needs about 21 N m/rad,
# which no scenario parameter gives (the contact model ties it to the normal stiffness).
extends: solanes2018_asg_delay
name: solanes2018_noise
description: ASMC with sensor noise, obstacle at the mid-point (Solanes 7.5).
duration: 40.0                   # [s] three laps after the approach
plant:
  sensor: {cutoff_hz: 73.0, delay_samples: 1, noise_std_force: 0.1, noise_std_torque: 0.002}
overrides:
  - controller.stack.levels[0].tasks[1].gains=[2.3, 2.3]
