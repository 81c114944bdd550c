# yaml-language-server: $schema=../schemas/stack.schema.json
# The same tasks as free_space, realised through the dynamics: decision [q''; tau] with
# M q'' + h = tau + J_n^T F as a hard equality and the torque limits as bounds.
# The joint friction is not in the controller's model, so the gains are higher than the
# kinematic stack's (K_Tp = 400 1/s^2, K_Tv = 40 1/s) and the rate too (scenario: 200 Hz).
name: free_space_torque
formulation: torque
hard:
  - {type: joint_limits, horizon: 0.2}
  - {type: torque_limits}
levels:
  - name: tracking
    tasks:
      - {type: pose_tracking, reference: path, kp: 400.0, kv: 40.0}   # [1/s^2], [1/s]
  - name: posture
    tasks:
      - {type: posture, kp: 25.0, kv: 10.0}                          # [1/s^2], [1/s]
