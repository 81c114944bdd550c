# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 7.5 second paragraph: "classical continuous control approaches present a
# similar switching behavior when large correction gains are used ... and non-negligible noise is
# introduced in the feedback loop". The CAC (Section 5, the 7.1 gains; the lateral forces fed
# back as in 7.2, Fig. 10a) on the noise conditions of solanes2018_noise: the plate at the
# mid-point, the one-sample force delay, the face on the sheet's 270 kN/m local layer and white
# noise of 0.1 N on each force and 2 N mm on each torque the controller reads. The study
# solanes2018_cac_large_gains raises the z row's gains towards the loop's stability edge and
# runs it at the three noise levels of solanes2018_noise.
extends: solanes2018_obstacle_midpoint
name: solanes2018_cac_noise
description: CAC with sensor noise, obstacle at the mid-point (Solanes 7.5, second paragraph).
duration: 40.0                   # [s] three laps after the approach
plant:
  surface: {local_stiffness: 270000.0}   # [N/m] k_l under the face, as solanes2018_noise
  sensor: {cutoff_hz: 73.0, delay_samples: 1, noise_std_force: 0.1, noise_std_torque: 0.002}
controller:
  stack: solanes2018_cac
  updaters: []
metrics:
  lateral_limit: 20.0            # [N] the ASMC's F_max, for the same metrics
