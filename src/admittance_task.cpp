// The rows of the admittance task (admittance_task.hpp), in the operation order of
// wbc.control.tasks.admittance.
#include "admittance_task.hpp"

namespace wbc {

namespace {

// y = M^T x for a 3 x 3 matrix M read with `row_stride` (R^T of the transform's block).
void transpose_times(const double* M, std::ptrdiff_t row_stride, const double x[3], double y[3]) {
  for (int i = 0; i < 3; ++i)
    y[i] = M[0 * row_stride + i] * x[0] + M[1 * row_stride + i] * x[1] +
           M[2 * row_stride + i] * x[2];
}

// y = M x for a row-major 3 x 3 matrix M.
void times(const double M[9], const double x[3], double y[3]) {
  for (int i = 0; i < 3; ++i) y[i] = M[3 * i] * x[0] + M[3 * i + 1] * x[1] + M[3 * i + 2] * x[2];
}

// (LR)^-1 vec = [R^T vec_lin; R^T (E vec_ang)] (eq. 4), into out (6,).
void to_tool(const double* R, std::ptrdiff_t row_stride, const double E[9], const double vec[6],
             double out[6]) {
  transpose_times(R, row_stride, vec, out);
  double E_vec[3];
  times(E, vec + 3, E_vec);
  transpose_times(R, row_stride, E_vec, out + 3);
}

}  // namespace

void Admittance::rows(const double* pose_ref, const double* pose_rate_ref,
                      const double* pose_acc_ref, const double* transform_tool_to_world,
                      const double* pose_tool, const double* pose_rate_tool,
                      const double* wrench_in_tool, const double* drift_tool_local,
                      const double* jacobian_tool_local, const double* v, std::size_t nv,
                      double force_z, bool use_lateral_forces, StridedRows A, double* b,
                      double* error) const {
  const double* R = transform_tool_to_world;  // the (3, 3) block of the (4, 4) transform
  constexpr std::ptrdiff_t kRowStride = 4;
  double E[9];
  rates_matrix(pose_tool[3], pose_tool[4], E);

  // e = p_ref - p, angles wrapped; e_n = (LR)^-1 e
  double e[6];
  for (int k = 0; k < 6; ++k) e[k] = pose_ref[k] - pose_tool[k];
  for (int k = 3; k < 6; ++k) e[k] = wrap_angle(e[k]);
  double e_n[6];
  to_tool(R, kRowStride, E, e, e_n);

  // p'_n,ref = (LR)^-1 p'_ref, kept on x, y, gamma (41)
  double pd_n[6];
  to_tool(R, kRowStride, E, pose_rate_ref, pd_n);
  for (int k = 0; k < 6; ++k) pd_n[k] *= kKeep[k];

  // p''_n,ref = (LR)^-1 (p''_ref - L' R J_n q'): the L' term at the tool's actual angles and
  // rates, R^T E' rho' on the angular rows; kept on x, y, gamma (42)
  double E_dot[9];
  rates_matrix_dot(pose_tool[3], pose_tool[4], pose_rate_tool[3], pose_rate_tool[4], E_dot);
  double pdd_n[6];
  to_tool(R, kRowStride, E, pose_acc_ref, pdd_n);
  double E_dot_rate[3], L_dot_term[3];
  times(E_dot, pose_rate_tool + 3, E_dot_rate);
  transpose_times(R, kRowStride, E_dot_rate, L_dot_term);
  for (int k = 0; k < 3; ++k) pdd_n[3 + k] += L_dot_term[k];
  for (int k = 0; k < 6; ++k) pdd_n[k] *= kKeep[k];

  // the tool's twist J_n q' and the spatial drift (classical drift minus omega x v)
  const double* J = jacobian_tool_local;
  double twist[6];
  for (int i = 0; i < 6; ++i) {
    const double* J_row = J + static_cast<std::size_t>(i) * nv;
    double sum = 0.0;
    for (std::size_t j = 0; j < nv; ++j) sum += J_row[j] * v[j];
    twist[i] = sum;
  }
  const double* w = twist + 3;  // omega, tool frame [rad/s]
  const double* lin = twist;    // v, tool frame [m/s]
  double drift[6];
  for (int k = 0; k < 6; ++k) drift[k] = drift_tool_local[k];
  drift[0] -= w[1] * lin[2] - w[2] * lin[1];
  drift[1] -= w[2] * lin[0] - w[0] * lin[2];
  drift[2] -= w[0] * lin[1] - w[1] * lin[0];

  // Delta F = F - [0, 0, F_z,ref, 0, 0, 0] (43)
  double dF[6];
  for (int k = 0; k < 6; ++k) dF[k] = wrench_in_tool[k];
  dF[2] -= force_z;
  if (!use_lateral_forces) dF[0] = dF[1] = 0.0;

  // eq. (44): A = M_d J_n and
  // b = Delta F + K_d e_n - C_d (J_n q' - p'_n,ref) - M_d (J_n' q' - p''_n,ref)
  const double *Md = gains.mass, *Cd = gains.damping, *Kd = gains.stiffness;
  for (int i = 0; i < 6; ++i) {
    const double* J_row = J + static_cast<std::size_t>(i) * nv;
    double* A_row = A.data + static_cast<std::ptrdiff_t>(i) * A.row_stride;
    for (std::size_t j = 0; j < nv; ++j)
      A_row[static_cast<std::ptrdiff_t>(j) * A.col_stride] = Md[i] * J_row[j];
    b[i] = dF[i] + Kd[i] * e_n[i] - Cd[i] * (twist[i] - pd_n[i]) - Md[i] * (drift[i] - pdd_n[i]);
    error[i] = e_n[i];
  }
}

}  // namespace wbc
