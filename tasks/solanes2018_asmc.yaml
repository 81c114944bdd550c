# yaml-language-server: $schema=../schemas/stack.schema.json
# Solanes et al. 2018: adaptive sliding-mode task priority for surface conditioning (ASMC).
# Parameters of Section 6.1 (T_s = 20 ms is the scenario's controller rate, 50 Hz).
name: solanes2018_asmc
formulation: acceleration
hard:
  - {type: joint_limits, horizon: 0.2}
levels:
  - name: constraints                       # level 1 (Section 4.3)
    tasks:
      - type: force_equality                # eq. 27-30, 34: F_z = F_z,ref, F_alpha = F_beta = 0
        axes: [z, alpha, beta]
        targets: {z: -15.0}                 # F_z,ref [N] (pressing: F_z < 0 in the tool frame)
        k: 0.15                             # K_eq [s]
        gains: [0.33, 16.0, 16.0]           # W_eq,z, W_eq,alpha, W_eq,beta [-]
        switching_gain: 0.06                # u+ [m/s^2]
      - type: force_limit                   # eq. 31-34: |F_x|, |F_y| <= F_max
        mode: smc                           # the paper's sliding mode; `qp` for a QP barrier
        axes: [x, y]
        f_max: 20.0                         # F_x,max = F_y,max [N]
        k: 0.15                             # K_in [s]
        gains: [2.3, 2.3]                   # W_in,x, W_in,y: u_x+ = 0.138 m/s^2 (Fig. 3)
        switching_gain: 0.06                # u+ [m/s^2]
  - name: tracking                          # level 2 (eq. 37): x, y and yaw only
    tasks:
      - type: pose_tracking
        reference: path
        axes: [x, y, yaw]
        kp: 3.0                             # K_Tp [1/s^2]
        kv: 5.0                             # K_Tv [1/s]
        switching_gain: 0.01                # u_T+ [m/s^2]
        drift_compensation: false           # the switching term compensates J'q' (paper)
  - name: posture                           # level 3 (eq. 38)
    tasks:
      - {type: posture, kp: 1.0, kv: 0.5}   # K_3p [1/s^2], K_3v [1/s]; q0 = robot home
