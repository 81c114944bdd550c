// The rows of one tick's problem (wbc.solvers.problem.Problem), read in place by the compiled solvers and
// checks: the hard rows, then the levels in priority order. Each group holds
//
//   A x = b       (A (m_eq, n) row-major, b (m_eq), row weights w_eq (m_eq)),
//   lower <= C x <= upper   (C (m_in, n) row-major, lower, upper (m_in), slack weights w_in),
//
// and the level weight of the weighted solver. The arrays belong to the Python Problem, which
// the tasks write into every tick; the pointers stay valid as long as it lives (its arrays are
// never replaced: wbc.solvers.problem.LevelRows is frozen).
//
// No Pinocchio here; Eigen only.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "hqp_level.hpp"  // RowMatrix

namespace wbc {

struct LevelRowsView {
  const double* A = nullptr;
  const double* b = nullptr;
  const double* w_eq = nullptr;
  const double* C = nullptr;
  const double* lower = nullptr;
  const double* upper = nullptr;
  const double* w_in = nullptr;
  Eigen::Index m_eq = 0, m_in = 0, n = 0;
  double weight = 1.0;  // the level's weight in the weighted solver [-] (inf: the hard rows)

  Eigen::Map<const RowMatrix> A_rows() const { return {A, m_eq, n}; }
  Eigen::Map<const Eigen::VectorXd> b_vec() const { return {b, m_eq}; }
  Eigen::Map<const Eigen::VectorXd> w_eq_vec() const { return {w_eq, m_eq}; }
  Eigen::Map<const RowMatrix> C_rows() const { return {C, m_in, n}; }
  Eigen::Map<const Eigen::VectorXd> lower_vec() const { return {lower, m_in}; }
  Eigen::Map<const Eigen::VectorXd> upper_vec() const { return {upper, m_in}; }
  Eigen::Map<const Eigen::VectorXd> w_in_vec() const { return {w_in, m_in}; }
};

struct ProblemView {
  Eigen::Index n = 0;  // decision variables
  LevelRowsView hard;
  std::vector<LevelRowsView> levels;
};

// (||A x - b||, ||max(0, C x - upper, lower - C x)||) of one group at x (n), the norms sqrt(r.r)
// (wbc.solvers.problem.LevelRows.residual); a NaN in C x or a bound gives NaN, as np.maximum does.
void rows_residual(const LevelRowsView& rows, const double* x, double& eq, double& in);

// The rank of a group's equality rows that are not zero, each scaled to unit norm (Solanes
// 4.6.2; wbc.control.controller.level_rank): the number of singular values above `tolerance`, the rows
// counted, and the smallest singular value (0 with more rows than unknowns, inf with no row).
struct RowsRank {
  int rank = 0;
  int rows = 0;
  double smallest_singular_value = 0.0;
};

// Returns false if the Jacobi sweeps did not converge (rank unspecified).
bool unit_rows_rank(const LevelRowsView& rows, double tolerance, RowsRank& out);

}  // namespace wbc
