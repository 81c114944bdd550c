// The hqp cascade (wbc.solvers.hqp.HqpSolver, backend proxsuite): one ProxSuite QP per level, in
// the null space of every equality row above, over the rows of a tick (problem_rows.hpp).
//
// With x the solution so far and Z an orthonormal basis of the null space of the rows above,
// level k solves over (y, w), w the slacks of its own inequality rows,
//
//   min 1/2 |A_k (x + Z y) - b_k|^2_W + 1/2 |w|^2_Win + eps/2 |y|^2
//   s.t. l_h <= C_h (x + Z y) <= u_h, the kept rows of the levels above, l_k <= C_k (x + Z y) - w <= u_k
//
// (hqp_level.hpp assemble_level), then x += Z y and Z <- Z V_perp (null_space_update). The kept
// bounds of a level are [min(l, C x) - relaxation, max(u, C x) + relaxation] at its solution
// (strict priority: the levels below keep its optimal violation). The hard equalities (the
// dynamics of the torque formulation) come first: their least-norm solution and null space.
//
// A level is first solved as the least squares of its equalities (the fast path): if no
// inequality row is violated there, it is the QP's unique optimum and ProxSuite is not called.
// Otherwise its QP runs: cold the first time and after a failure, then warm-started from the
// previous result (once more cold if the warm start fails); a solved QP is polished on its
// active set (hqp_level.hpp polish_on_active_set), which makes the point exact and reproducible.
//
// A level whose QP fails before any level was solved may hold rows that cannot hold together:
// its point of least violation (min 1/2 1e-6 |z|^2 + 1/2 |s|^2, lo <= C z - s <= up) names them;
// the cascade stops there, or (relax_infeasible) takes that point and goes on. A level whose QP
// fails later is feasible by construction (y = 0 holds every row above): it is held, contributes
// nothing, and the cascade goes on.
//
// Each QP is ProxSuite's dense QP through its C++ API (dense_qp.hpp).
#pragma once

#include <Eigen/Core>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "problem_rows.hpp"

namespace wbc {

// HqpOptions of wbc.solvers.hqp (the same names and defaults).
struct HqpSettings {
  double eps_abs = 1e-6;
  int max_iter = 1000;
  double eps_dual_infeasibility = 1e-12;
  bool polish = true;
  double active_dual_tolerance = 1e-9;
  double relaxation = 1e-6;
  double rank_tolerance = 1e-9;
  bool relax_infeasible = false;  // on_infeasible: relax
  bool fast_path = true;
  double regularization = 1e-8;
};

// What happened at one level.
enum class LevelOutcome : int {
  NO_FREEDOM = 0,  // no freedom left: the level cannot change x
  FAST_PATH = 1,   // solved by its equalities alone
  QP = 2,          // solved by its QP
  HELD = 3,        // its QP failed although feasible: x left at the levels above
  RELAXED = 4,     // its rows could not hold together: their least violation (relax_infeasible)
  FAILED = 5,      // its rows could not hold together, or no QP could say which: the solve stops
};

struct LevelReport {
  LevelOutcome outcome = LevelOutcome::NO_FREEDOM;
  int iterations = -1;     // ProxSuite's iterations (-1: no QP ran)
  std::string status;      // ProxSuite's status of the level's QP (PROXQP_SOLVED, ...)
  Eigen::VectorXd slack;   // RELAXED, FAILED: each inequality row's violation at the least one
};

class HqpCascade {
 public:
  explicit HqpCascade(const HqpSettings& settings);
  ~HqpCascade();
  HqpCascade(const HqpCascade&) = delete;
  HqpCascade& operator=(const HqpCascade&) = delete;

  // Drops every workspace (the next solve starts cold).
  void reset();

  // Solves the tick's problem into x (n). Returns false if a level FAILED (the last report; x is
  // the solution of the levels above it). reports gets one entry per level reached.
  bool solve(const ProblemView& problem, Eigen::VectorXd& x, std::vector<LevelReport>& reports);

  const HqpSettings settings;

 private:
  struct Workspace;  // the matrices and the ProxSuite QP of one level at one null-space size
  Workspace& workspace(std::size_t level, Eigen::Index nz, Eigen::Index m_in,
                       Eigen::Index n_slack);
  std::map<std::pair<std::size_t, Eigen::Index>, std::unique_ptr<Workspace>> workspaces_;
};

}  // namespace wbc
