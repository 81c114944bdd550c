# yaml-language-server: $schema=../schemas/scenario.schema.json
# Solanes et al. 2018, 6.2 case A: adaptive sliding-mode task priority (ASMC) pressing a flat
# flexible target with 15 N while tracking a circle (radius 80 mm, period 10 s); a 10 mm thick
# plate lies on the target with its straight edge across the circle at the mid-point of each
# lap, and the obstacle inequality keeps |F_x|, |F_y| <= 20 N while the tool slides along it.
#
# Choices (the paper gives forces, not stiffnesses):
# - target stiffness K_e = 20000 N/m: 15 N is a 0.75 mm deflection of the sheet on the table; the
#   chattering band of eq. (20) in force, T_s u_z+ K_e = 0.02 * 0.0198 * 20000 = 8 N, is the
#   paper's (force peaks of about 10 N, Section 7.5). A softer target (5000 N/m) lets the moment
#   of the obstacle's push on the tool's side tilt the tool until its face lifts and it tips over
#   the plate's edge; 20000 N/m keeps the tilt below 0.03 rad;
# - obstacle: a 230 x 300 x 10 mm plate (the paper's white plate) whose edge stands 30 mm inside
#   the tool's path at the mid-point (x = 0.2788 m: the 43 mm tool is held at x >= 0.3003 m while
#   the reference reaches 0.2703 m), so the reference runs into it for about 2.8 s of each lap;
#   lateral stiffness 2000 N/m (plate, sheet and the arm's own compliance in series): 20 N is
#   10 mm of push and the band T_s u_x+ K = 0.02 * 0.138 * 2000 = 5.5 N;
# - adaptation speed of the inequality gain mu_in = 0.2 1/s instead of the paper's 0.02: a violated
#   tick changes u_x+ by T_s mu_in = 0.004 m/s^2. The plate holds the constraint active for a few
#   tens of ticks per lap, so with 0.02 the gain would need about a hundred laps to converge
#   (measured: 0.225 -> 0.221 m/s^2 in six laps); with 0.2 it converges in four to six laps.
name: solanes2018_obstacle_midpoint
description: ASMC on the panda, obstacle at the mid-point of the circle (Solanes 6.2 case A).
robot: panda
duration: 40.0                   # [s] three laps after the approach
seed: 0
plant:
  dt: 0.001                      # [s] 1 kHz
  friction: true
  surface:
    position: [0.0, 0.0, 0.380]  # [m] the tool starts 3.5 mm above it
    stiffness: 20000.0           # K_e [N/m]
    damping: 20.0                # D_e [N s/m]
    mu: 0.02                     # [-] tool on polycarbonate
  obstacles:
    - name: plate
      center: [0.1638, 0.0]      # [m] surface frame = world x, y: x span [0.0488, 0.2788]
      size: [0.230, 0.300]       # [m] y span [-0.150, 0.150]
      height: 0.010              # [m]
      stiffness: 2000.0          # [N/m]
  sensor: {cutoff_hz: 73.0}      # [Hz] Net F/T filter (6.1 iii)
  safety: {max_normal_force: 100.0, max_lateral_force: 60.0}   # [N]
controller:
  rate_hz: 50                    # [Hz] T_s = 20 ms
  solver: nullspace              # the paper's pseudoinverse recursion (eq. 7-8)
  stack: solanes2018_asmc
  updaters:
    - {type: switching_gain, task: force_equality, mu: 0.02}              # eq. 21, mu_eq [1/s]
    - {type: inequality_switching_gain, task: force_limit, mu: 0.2}      # eq. 22, mu_in [1/s]
references:
  path:
    type: circle
    radius: 0.08                 # [m]
    period: 10.0                 # [s] counter-clockwise seen from above
    start_time: 3.0              # [s] approach and settle on the surface first
    ramp_time: 1.0               # [s]
    # center omitted: the circle starts at the home tool position (0.4303, 0); mid-point (0.2703, 0)
metrics:
  tracking_start: 3.0            # [s]
