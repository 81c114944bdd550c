# yaml-language-server: $schema=../schemas/stack.schema.json
# Solanes et al. 2018, Section 5 and 7.1: classical admittance control (CAC), the baseline.
# One 6-row equality (eq. 44) replaces levels 1 and 2 of the ASMC stack; posture below.
name: solanes2018_cac
formulation: acceleration
hard:
  - {type: joint_limits, horizon: 0.2}
levels:
  - name: admittance
    tasks:
      - type: admittance
        reference: path
        mass: [37, 37, 48, 1, 1, 1]          # M_d [kg, kg m^2]
        damping: [187, 187, 240, 5, 5, 5]    # C_d [N s/m, N m s/rad]; the 6th is missing in the text
        stiffness: [250, 250, 0, 0, 0, 0.5]  # K_d [N/m, N m/rad] (eq. 40)
        force_z: -15.0                       # F_z,ref [N]
        use_lateral_forces: true             # F_x, F_y as "soft obstacles" (7.2)
  - name: posture
    tasks:
      - {type: posture, kp: 1.0, kv: 0.5}
