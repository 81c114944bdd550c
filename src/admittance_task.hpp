// The rows of the admittance task (wbc.control.tasks.admittance.Admittance), Solanes et al. 2018,
// eq. (39)-(44): the classical admittance controller the paper compares against.
//
// In the tool frame, M_d e_n'' + C_d e_n' + K_d e_n = -Delta F (39) gives the 6-row equality
//   M_d J_n qdd = Delta F + K_d e_n - C_d (J_n q' - p'_n,ref) - M_d (J_n' q' - p''_n,ref)     (44)
// with e_n = (LR)^-1 (p_ref - p) (angles wrapped into [-pi, pi)), (LR)^-1 = diag(R^T, R^T E),
// p'_n,ref = (LR)^-1 p'_ref and p''_n,ref = (LR)^-1 p''_ref + [0; R^T E' rho'] (the text under
// eq. 43, with L' along the tool's actual angles and angle rates rho'), both kept on x, y and
// gamma only (41)-(42); Delta F = F - [0, 0, F_z,ref, 0, 0, 0] (43), and J_n' q' the spatial
// acceleration drift of the tool frame (the classical drift minus omega x v).
//
// The operations run in the order of the NumPy code of the task; the 3 x 3 and 6 x nv products
// are plain sums in index order (NumPy's go through BLAS), so the rows agree to round-off.
#pragma once

#include <cmath>
#include <cstddef>

#include "pose_tracking.hpp"  // StridedRows, wrap_angle
#include "rpy.hpp"            // rates_matrix, rates_matrix_dot

namespace wbc {

// The gains of eq. (39)-(40), diagonal, configured once.
struct AdmittanceGains {
  double mass[6];       // M_d [kg, kg m^2]
  double damping[6];    // C_d [N s/m, N m s/rad]
  double stiffness[6];  // K_d [N/m, N m/rad] (eq. 40)
};

struct Admittance {
  AdmittanceGains gains;

  // The rows of the pose that eq. (41)-(42) keep in the reference rates: x, y and gamma.
  static constexpr double kKeep[6] = {1.0, 1.0, 0.0, 0.0, 0.0, 1.0};

  // Eq. (44) at one tick. pose_ref, pose_rate_ref, pose_acc_ref (6,): the reference p, p', p''
  // [m, rad, /s, /s^2] in world and Solanes' angles; transform_tool_to_world (4, 4) row-major;
  // pose_tool, pose_rate_tool (6,): the tool's pose and its rate; wrench_in_tool (6,): the wrench
  // the environment exerts on the tool, tool frame [N, N m]; drift_tool_local (6,): the classical
  // drift J_n' q' in the tool frame; jacobian_tool_local: J_n (6, nv) row-major; v (nv,) [rad/s];
  // force_z = F_z,ref [N]; use_lateral_forces: feed F_x, F_y back (else they are zero in Delta F).
  // Writes the rows A (6, nv) (the columns of qdd) = M_d J_n, b (6,) [N, N m] and the error
  // e_n (6,) [m, rad].
  void rows(const double* pose_ref, const double* pose_rate_ref, const double* pose_acc_ref,
            const double* transform_tool_to_world, const double* pose_tool,
            const double* pose_rate_tool, const double* wrench_in_tool,
            const double* drift_tool_local, const double* jacobian_tool_local, const double* v,
            std::size_t nv, double force_z, bool use_lateral_forces, StridedRows A, double* b,
            double* error) const;
};

}  // namespace wbc
