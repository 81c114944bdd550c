# yaml-language-server: $schema=../schemas/robot.schema.json
# Franka Emika Panda (7R) with a flat polishing tool on the flange instead of the hand.
# Schema: see the README section "Robot descriptions". Units: SI, angles in [rad].
name: panda
urdf:
  package: example-robot-data          # URDFs and meshes shipped by this Python package
  path: example-robot-data/robots/panda_description/urdf/panda.urdf
locked_joints: [panda_finger_joint1, panda_finger_joint2]
# The hand stays in the dynamic model (its 0.73 kg stands in for the sensor and tool), but is not
# drawn: the tool sits on the flange.
hidden_links: [panda_hand, panda_leftfinger, panda_rightfinger]
sensor:                                # 6-axis force/torque sensor, measuring frame on its top face
  name: ft_sensor
  parent: panda_link8                  # the flange
  translation: [0.0, 0.0, 0.035]       # [m] sensor body 35 mm thick
  rpy: [0.0, 0.0, 0.0]                 # [rad]
tool:                                  # flat tool 43 x 43 x 10 mm, frame at the face centre, Z out
  name: tool
  parent: ft_sensor
  translation: [0.0, 0.0, 0.010]       # [m] the tool's thickness
  rpy: [0.0, 0.0, 0.0]
  shape: {kind: flat, size_x: 0.043, size_y: 0.043, thickness: 0.010}
# Tool pointing straight down at (0.43, 0, 0.38) m, tool X along world X, tool Y along -world Y.
home: [0.0, -0.35, 0.0, -2.45, 0.0, 2.10, 0.0]   # tool X along world X
limits:                                # position, velocity, torque: from the URDF
  acceleration: [15.0, 7.5, 10.0, 12.5, 15.0, 20.0, 20.0]   # [rad/s^2] (Franka datasheet)
joint_controller: {kp: 400.0, kd: 40.0}                     # [1/s^2], [1/s]
friction:
  viscous: [0.2, 0.2, 0.2, 0.2, 0.05, 0.05, 0.05]          # [N m s/rad]
  coulomb: [0.3, 0.3, 0.3, 0.3, 0.1, 0.1, 0.1]             # [N m]
  smoothing_velocity: 0.01                                  # [rad/s]
