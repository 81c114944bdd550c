# yaml-language-server: $schema=../schemas/scenario.schema.json
# Gierlak (2021), Assumption 6 and Theorem 1: the adaptive law (38)-(39) with nothing known, all
# estimates p_hat_tau(0), p_hat_n(0) of (A28)-(A29) at zero (no gravity, inertia or friction
# compensation at the start), instead of the identified arm of gierlak2021_depression. Everything
# else is that scenario (the 1 mm depression from about 30 s to 45 s). The arm sags onto the
# surface at t = 0 until the normal channel has learnt its weight. Run it at the scenario's 1 kHz:
# at 250 Hz the adaptation loop from zero estimates diverges (see the README's Fidelity table).
extends: gierlak2021_depression
name: gierlak2021_adaptation_zero
description: Adaptation from zero estimates over the depression (Gierlak 2021, (38)-(39)).
overrides:
  - controller.stack.levels[0].tasks[0].estimate_scale=0.0   # p_hat(0) = 0 [-]
