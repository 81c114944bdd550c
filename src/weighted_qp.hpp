// The weighted solver (wbc.solvers.weighted.WeightedSolver, backend compiled): every level in one
// QP over z = (x, w), w the slacks of the levels' inequality rows,
//
//   min  sum_k omega_k/2 (|A_k x - b_k|^2_{W_k} + |w_k|^2_{Win_k}) + eps/2 |x|^2
//   s.t. A_h x = b_h,   l_h <= C_h x <= u_h,   l_k <= C_k x - w_k <= u_k,
//
// with the level weights omega_k (default 1000^(L-1-k)): priorities hold only approximately. The
// QP is ProxSuite's dense QP through its C++ API, warm-started from the previous tick's result
// once one exists, and polished on its active set (hqp_level.hpp polish_on_active_set), which
// makes the optimum exact and reproducible whatever ProxSuite's last bits.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>

#include "problem_rows.hpp"

namespace wbc {

struct WeightedSettings {
  double eps_abs = 1e-6;
  int max_iter = 1000;
  double eps_dual_infeasibility = 1e-12;
  bool polish = true;
  double active_dual_tolerance = 1e-9;
  double regularization = 1e-8;  // eps [-]
};

class WeightedQP {
 public:
  explicit WeightedQP(const WeightedSettings& settings);
  ~WeightedQP();
  WeightedQP(const WeightedQP&) = delete;
  WeightedQP& operator=(const WeightedQP&) = delete;

  // Drops the workspace (the next solve starts cold).
  void reset();

  // Solves into x (n); returns false if ProxSuite found no solution (status says why).
  bool solve(const ProblemView& problem, Eigen::VectorXd& x);

  const WeightedSettings settings;
  std::string status;  // ProxSuite's status of the last solve (PROXQP_SOLVED, ...)
  int iterations = 0;  // its iterations

 private:
  struct Workspace;  // the QP's matrices and ProxSuite's workspace, for one problem shape
  std::unique_ptr<Workspace> workspace_;
};

}  // namespace wbc
