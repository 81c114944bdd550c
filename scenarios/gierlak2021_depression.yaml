# yaml-language-server: $schema=../schemas/scenario.schema.json
# Gierlak (2021), Section 5: point D of the 3-DOF arm travels a circle on a flexible plane while
# pressing with the sigmoid force (A18); a 1 mm deep depression (Fig. 8) is crossed from about
# t = 30 s to t = 45 s. Table A1 (K_e = 10000 N/m, mu = 0.04), Table A2 (trajectory), Table A3
# (gains, w_delta = 10000 N/m), (A30)-(A31) (adaptation gains).
name: gierlak2021_depression
description: Cooperative position/force control over a 1 mm depression (Gierlak 2021, Fig. 8-13).
robot: gierlak3dof
duration: 70.0                       # [s]
seed: 0
plant:
  dt: 0.001                          # [s]
  friction: true                     # joint friction of the robot YAML, (A9)
  surface:
    # The ball (radius 5 mm) centred on D touches the plane when D is at z = w = 0.19 m.
    position: [0.0, 0.0, 0.185]      # [m]
    stiffness: 10000.0               # K_e [N/m], Table A1
    damping: 0.0                     # [N s/m], (A17) has none
    mu: 0.04                         # [-], Table A1
    friction_velocity_eps: 0.001     # [m/s]
    defects:
      # The cap of the circle beyond the chord between the path's points at t = 30 s and
      # t = 45 s (the chord runs along `direction`); the flanks' midlines lie on that chord, so
      # the path crosses each 10 mm flank in about 1.5 s (at 6.8 mm/s across it).
      - kind: depression
        center: [0.32648, 0.09759]   # [m] surface frame = world xy
        direction: -3.03319          # [rad] along the chord
        length: 0.2                  # [m] along the chord
        width: 0.06                  # [m] across it
        depth: 0.001                 # [m], Fig. 8
        flank: 0.01                  # [m]
  sensor: {cutoff_hz: 73.0}          # [Hz] first-order low-pass of the force sensor
  safety: {max_normal_force: 100.0}  # [N]
controller:
  rate_hz: 1000                      # [Hz]
  solver: nullspace                  # the one level fixes tau; hqp also enforces the torque limits
  stack: gierlak2021
  updaters:
    - type: parameter_adaptation
      task: cooperative_force
      k_tau: 0.01                    # [-], Table A3
      k_n: 0.01                      # [-], Table A3
      # gamma_tau, gamma_n: (A30), (A31) by default. The first nine entries of Gamma_tau are
      # unreadable in the paper; wbc.papers.gierlak2021.parameter_adaptation.GAMMA_TAU_A30 chooses them
      # by analogy with Gamma_n and the readable tail (see its docstring).
references:
  path: {type: sigmoid_circle}       # Table A2 defaults: x_O 0.3371 m, R 0.1 m, w 0.19 m
  force: {type: sigmoid_force}       # Table A2 defaults: 10 N, w_n 5 1/s, 5 s, 67 s
