# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018: the plant of the paper's robot, as its text describes it, for the
# comparisons of Section 7 (CAC against ASMC). The world of solanes2018_obstacle_midpoint (the
# panda for the Sawyer, the 20 kN/m target, the 73 Hz sensor, 50 Hz control) with the arm's
# servo that the paper's statements call for instead of the default soft `pd` servo:
#
# - eq. (5): "a robot controller in charge of achieving a particular joint acceleration from
#   the commanded vector q''_c, and its dynamics is fast enough compared to that of q''_c":
#   the servo must achieve the command under the contact load. The default `pd` servo does not
#   (kp = 400 1/s^2 on the panda's 4.3 kg along tool z: a 1.7 kN/m spring in series with the
#   20 kN/m target), so it is replaced;
# - 6.1 ii: "the commanded joint accelerations ... are integrated to obtain the commanded joint
#   velocities sent to the robot controller": a joint velocity interface, the `velocity` servo
#   (it integrates the command and rejects the measured load);
# - its bandwidth, 50 Hz: "fast enough compared to q''_c" (eq. 5), whose sliding-mode part
#   switches at 1 / (2 T_s) = 25 Hz (4.6.3); the paper asks its sensor filter for a "relatively
#   small" attenuation there (73 Hz: |H(25 Hz)| = 0.95) and a 50 Hz first-order velocity loop
#   keeps 0.89 of it (time constant 3.2 ms, a sixth of T_s). On this plant the ASMC's force
#   peaks over its first 12 s are 8-10 N about the reference, the "around 10 N" of 7.5 (the
#   `pd` plant: 2-3 N; a 25 Hz loop: 15 N). Here the equality gain of eq. (21) then keeps
#   growing (u_z+ 0.02 -> 0.17 m/s^2 in 40 s; on the `pd` plant it falls to 0.002): phi does
#   not change sign every tick, and the band widens with the gain;
# - no command delay (3.6.2 names delays among the reasons a real system may need two or three
#   steps to cross a boundary, without a value): one control period of delay makes the ASMC
#   with the 6.1 gains hit the 100 N safety limit on the approach, and 5 plant steps (5 ms)
#   make it lose contact; the paper's ASMC keeps contact, so its robot's delay is well below
#   either. `wbc.papers.solanes2018.cac` gives the CAC's margin for any delay;
# - the sensor as 6.1 iii and 4.6.3 say: the 73 Hz first-order filter, no delay (inherited);
# - the face on a sheet (7.5, Fig. 5, 10b, 11b: torque peaks "around 400 N mm"): each face
#   point on its own 20 kN/m spring (a Winkler surface) gives the 43 mm face a rotational
#   stiffness of K_e a^2 / 12 = 3.1 N m/rad and torque peaks of 30 N mm on the 7.4 runs. The
#   paper's sheet (3 mm polycarbonate on the table, 6.1 iv) gives way as a whole under a locally
#   stiff contact, so the target is a sheet on a spring under a local layer k_l (wbc.sim.sheet):
#   pressed flat the face still meets K_e = 20 kN/m (the sheet's spring, 21.6 kN/m, in series
#   with k_l), tilted it meets k_l a^2 / 12. Measured on 7.4's ASMC run without error, 25 s
#   (wbc study run solanes2018_face): k_l = 135 / 270 / 400 / 600 kN/m give
#   torque peaks of 354 / 353 / 445 / 491 N mm (alpha or beta) and lose contact for 0.02 / 0 /
#   0.12 / 0.02 s (the layer is pressed 15 N / k_l, so a tilt of 2 (15 N / k_l) / a lifts the
#   face's edge: 2.6 mrad at 270 kN/m);
#   270 kN/m (41.6 N m/rad) is the paper's order and keeps contact.
# - eq. (21) read as the pseudo-code writes it (4.7, line 9: the weight W_eq adapts by T_s mu_eq
#   per tick and u+ multiplies it, `step: weight`), the reading of every Section 7 scenario. As
#   the text writes it (`step: gain`, 17 times faster) the gain runs away on this plant: the
#   backward-difference derivative gives sign runs of phi_eq,z of 2.3-2.7 ticks where eq. (21)
#   is neutral at 2, so u_z+ rises 0.04 -> 0.12 m/s^2 in 21 s and the force band (4-25 s, no
#   Jacobian error) is 1.6-33.6 N; the relaxation remark (`relaxation: 2` or 3) makes it
#   collapse instead (0.002 m/s^2: no switching margin left) with a 3.9 N band; `weight` keeps
#   it near its start (0.021 -> 0.026) with a 10.5-18.7 N band, the "around 10 N" peaks of 7.5
#   (wbc study run solanes2018_eq21; the README's "The readings of the papers").
#
# The CAC's z row is re-tuned on this plant the way 7.1 did it (see solanes2018_cac_profile).
extends: solanes2018_obstacle_midpoint
name: solanes2018_profile
description: The Solanes plant profile (velocity servo at 50 Hz, eq. 5 / 6.1 ii) on the ASMC main job.
plant:
  surface: {local_stiffness: 270000.0}          # [N/m] k_l of the face on the sheet; see above
  servo: {type: velocity, bandwidth_hz: 50.0}   # [Hz] 6.1 ii, eq. (5); see above
  command_delay: {periods: 0, steps: 0}         # [-] 3.6.2; see above
controller:
  updaters:                     # eq. (21) read as the pseudo-code (see above); eq. (22) as inherited
    - {type: switching_gain, task: force_equality, mu: 0.02, step: weight}   # mu_eq [1/s]
    - {type: inequality_switching_gain, task: force_limit, mu: 0.2}          # mu_in [1/s]
