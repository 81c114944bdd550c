// The rows of the sliding-mode force tasks (Solanes et al. 2018): force_equality
// (wbc.control.tasks.force_equality.ForceEquality, eq. 18, 27-30, 34) and force_limit
// (wbc.control.tasks.force_limit.ForceLimit, eq. 19, 31-34, or its QP barrier), with their state.
//
// Each selected axis i of the measured wrench in the tool frame (F_x, F_y, F_z [N],
// F_alpha, F_beta, F_gamma [N m]) has a constraint sigma_i, augmented with its rate,
// phi_i = sigma_i + K sigma_i' (eq. 18-19), where sigma' is the backward difference of the
// (already low-passed) sensor signal over the control period T_s. Each task writes one row per
// axis: the columns of the joint accelerations qdd [rad/s^2] of A, and b (or the upper bound).
// The state (gain weights W_i, phi(k), phi(k-1), sigma, the previous wrench, the active rows)
// lives here; Python reads and writes it through NumPy views (the switching-gain updaters change
// W_i in place, eq. 21-22).
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

namespace wbc {

// The columns of the joint accelerations of a task's rows: element (i, j) of A[:, qdd] at
// data[i * row_stride + j * col_stride] (strides in elements).
struct RowBlock {
  double* data;
  std::ptrdiff_t row_stride, col_stride;
};

// What both sliding-mode tasks share (wbc.control.tasks.force_equality.SlidingWrenchTask).
struct SlidingWrench {
  std::vector<int> axes;  // wrench index per row: x y z alpha beta gamma = 0..5
  double dt;              // control period T_s [s]
  std::size_t nv;         // joint accelerations (columns of the rows)
  std::vector<double> gains;     // W_i [-]
  std::vector<double> phi;       // phi_i(k) [N or N m]
  std::vector<double> phi_prev;  // phi_i(k-1)
  std::vector<double> error;     // sigma_i(k) [N or N m]
  std::vector<double> f_prev;    // the previous selected wrench [N or N m]
  bool has_prev = false;         // f_prev holds a value (the rate is 0 on the first tick)

  SlidingWrench(std::vector<int> axes, double dt, std::size_t nv);
  std::size_t size() const { return axes.size(); }

  // Derivative memory and phi cleared (the gains are reset by the caller).
  void reset();

  // The selected component f_i of wrench (6,) [N, N m] and its backward difference f_i' over
  // T_s (0 on the first tick) [N/s, N m/s]; remembers f_i for the next tick.
  void measure(std::size_t i, const double* wrench, double& f, double& f_rate);

  // Eq. (18)-(19): phi(k-1) <- phi(k), phi(k) = sigma + K sigma', error = sigma.
  void update_phi(std::size_t i, double sigma, double sigma_rate, double k);
};

// force_equality: sigma_i = F_i - F_i,ref (eq. 27-29), and the row (eq. 30, 34)
//   K_eq (J_n qdd)_i = -s W_eq,i sign(phi_i) u+,
// s = stiffness_sign (-1 in wbc's restoring-force convention).
struct ForceEquality : SlidingWrench {
  std::vector<double> reference;  // F_i,ref [N or N m]

  ForceEquality(std::vector<int> axes, double dt, std::size_t nv, std::vector<double> reference);

  // The rows from wrench_in_tool (6,) and jacobian_tool_local (6, nv) row-major: A (n, nv)
  // and b (n,) [m/s^2]; K_eq = k [s], u+ = switching_gain [m/s^2].
  void compute(const double* wrench, const double* jacobian, RowBlock A, double* b, double k,
               double switching_gain, double stiffness_sign);
};

// force_limit: sigma_i = |F_i| - F_max (eq. 31-33), in two modes.
struct ForceLimit : SlidingWrench {
  std::unique_ptr<bool[]> active;  // phi_i > 0

  ForceLimit(std::vector<int> axes, double dt, std::size_t nv);
  void reset();

  // smc (eq. 14, 33-34): while phi_i > 0 the row K_in sign(F_i) (J_n qdd)_i = -s W_in,i u+,
  // else a zero row with b_i = 0.
  void compute_smc(const double* wrench, const double* jacobian, RowBlock A, double* b,
                   double k, double switching_gain, double stiffness_sign, double f_max);

  // qp: the barrier phi' <= -gamma phi with F' ~ -K_s (J_n qd), divided by K_in K_s:
  //   -sign(F_i) (J_n qdd)_i <= (-gamma phi_i - sigma_i') / (K_in K_s) + sign(F_i) (dJ_n qd)_i,
  // gamma = recovery_rate while phi_i > 0, else barrier_rate [1/s]; drift (6,) [m/s^2, rad/s^2].
  void compute_qp(const double* wrench, const double* jacobian, const double* drift, RowBlock A,
                  double* upper, double k, double f_max, double stiffness_estimate,
                  double barrier_rate, double recovery_rate);
};

}  // namespace wbc
