# yaml-language-server: $schema=../schemas/robot.schema.json
# Universal Robots UR5 (6R) with the same flat tool as the panda on its tool0 flange.
name: ur5
urdf:
  package: example-robot-data
  path: example-robot-data/robots/ur_description/urdf/ur5_robot.urdf
sensor:
  name: ft_sensor
  parent: tool0                        # the flange, Z out of the flange
  translation: [0.0, 0.0, 0.035]       # [m]
  rpy: [0.0, 0.0, 0.0]                 # [rad]
tool:
  name: tool
  parent: ft_sensor
  translation: [0.0, 0.0, 0.010]       # [m]
  rpy: [0.0, 0.0, 0.0]
  shape: {kind: flat, size_x: 0.043, size_y: 0.043, thickness: 0.010}
home: [0.0, -1.9, 1.9, -1.571, -1.571, 0.0]   # [rad] tool pointing down in front of the base
limits:
  velocity: [3.15, 3.15, 3.15, 3.2, 3.2, 3.2]             # [rad/s]
  acceleration: [10.0, 10.0, 10.0, 15.0, 15.0, 15.0]      # [rad/s^2]
joint_controller: {kp: 400.0, kd: 40.0}                   # [1/s^2], [1/s]
friction:
  viscous: [0.5, 0.5, 0.5, 0.1, 0.1, 0.1]                 # [N m s/rad]
  coulomb: [0.5, 0.5, 0.5, 0.2, 0.2, 0.2]                 # [N m]
