# yaml-language-server: $schema=../schemas/stack.schema.json
# Hold the tool at a fixed pose (the `path` reference) with stiff gains; posture below.
name: hold_pose
formulation: acceleration
hard:
  - {type: joint_limits, horizon: 0.2}
levels:
  - name: hold
    tasks:
      - {type: pose_tracking, reference: path, kp: 25.0, kv: 10.0}   # K_Tp [1/s^2], K_Tv [1/s]
  - name: posture
    tasks:
      - {type: posture, kp: 1.0, kv: 0.5}
