# The same tasks as free_space, realised through the dynamics: decision [q''; tau] with
# M q'' + h = tau + J_n^T F as a hard equality and the torque limits as bounds.
name: free_space_torque
formulation: torque
hard:
  - {type: joint_limits, horizon: 0.2}
  - {type: torque_limits}
levels:
  - name: tracking
    tasks:
      - {type: pose_tracking, reference: path, kp: 3.0, kv: 5.0}
  - name: posture
    tasks:
      - {type: posture, kp: 1.0, kv: 0.5}
