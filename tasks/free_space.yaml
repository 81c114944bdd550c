# yaml-language-server: $schema=../schemas/stack.schema.json
# Free-space tracking: the tool follows a pose reference, the posture uses the redundancy.
# Gains: Solanes et al. 2018, section 6.1 (K_Tp = 3, K_Tv = 5, K_3p = 1, K_3v = 0.5).
name: free_space
formulation: acceleration
hard:
  - {type: joint_limits, horizon: 0.2}          # position (0.2 s look-ahead), velocity, acceleration
levels:
  - name: tracking
    tasks:
      - type: pose_tracking
        reference: path                          # the scenario's `references.path`
        axes: [x, y, z, roll, pitch, yaw]
        kp: 3.0                                  # K_Tp [1/s^2]
        kv: 5.0                                  # K_Tv [1/s]
        switching_gain: 0.0                      # u_T+ [m/s^2]; the paper's 0.01 adds chattering
        drift_compensation: true                 # subtract J'q' (eq. 3)
  - name: posture
    tasks:
      - {type: posture, kp: 1.0, kv: 0.5}        # K_3p [1/s^2], K_3v [1/s]; q0 = home
