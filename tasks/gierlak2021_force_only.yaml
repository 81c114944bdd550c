# yaml-language-server: $schema=../schemas/stack.schema.json
# Gierlak (2021) with w_delta = 0: the cooperative law reduces to pure force control in the
# normal direction (Section 5, Fig. 14); otherwise the stack gierlak2021.
name: gierlak2021_force_only
formulation: torque
hard:
  - {type: torque_limits}
levels:
  - name: cooperative
    tasks:
      - type: cooperative_force
        path: path                   # sigmoid circle of point D, (A20)-(A27)
        force: force                 # sigmoid F_end, (A18)
        stiffness: 10000.0           # K_e [N/m] of delta_0 = F_end / K_e, (7)
        w_delta: 0.0                 # [N/m] pure force control (Fig. 14, w_delta = 0)
        kd_tangential: [1.0, 1.0]    # K_Dtau [kg/s]
        kd_normal: 0.002             # K_Dn [s]
        lambda_tangential: [3.0, 3.0]  # Lambda_tau [1/s]
        lambda_normal: 3.5           # Lambda_n [1/s]
        robust_tangential: 1.0e-4    # K_tau [N], (34)
        robust_normal: 1.0e-5        # K_n [N], (35)
        # The plant's joint friction acts per Pinocchio joint (q3 relative, see
        # robots/gierlak3dof.yaml); the model's friction (A9) follows it. With a plant whose
        # friction acts on the paper's drive coordinates, set "paper".
        friction_coordinates: joints
        # p_hat(0): the robot's p1..p13 of Table A1 (an identified arm), the entries p_i P_e of
        # (A28)-(A29) at zero: nothing is known of the environment's stiffness.
        estimate_scale: 1.0
        estimate_stiffness: null
