// A dense convex QP solved by ProxSuite's proxqp (its dense backend, header-only, through its C++
// API), the only units that instantiate it (dense_qp.cpp, dense_qp_solve.cpp), for the hqp
// cascade and the weighted solver:
//
//   min_z 1/2 z^T H z + g^T z   s.t.   A z = b,   lo <= C z <= up   (infinite bounds allowed).
//
// A solve is cold (ProxSuite's init, from its equality-constrained initial guess) or warm (its
// update, from the previous result); the workspace is allocated once per size.
#pragma once

#include <Eigen/Core>
#include <memory>

namespace wbc {

struct DenseQPSettings {
  double eps_abs = 1e-6;        // absolute tolerance (eps_rel is 0)
  int max_iter = 1000;
  double eps_dual_inf = 1e-4;   // ProxSuite's test of dual infeasibility (its default)
};

class DenseQP {
 public:
  // n unknowns, n_eq equality and n_in inequality rows.
  DenseQP(Eigen::Index n, Eigen::Index n_eq, Eigen::Index n_in, const DenseQPSettings& settings);
  ~DenseQP();
  DenseQP(const DenseQP&) = delete;
  DenseQP& operator=(const DenseQP&) = delete;

  // Solves from ProxSuite's initial guess (init), or warm-started from the previous result
  // (update); a block with no rows (n_eq or n_in 0) is passed as absent. Row-major or
  // column-major matrices; they are copied into ProxSuite's workspace.
  void solve(bool warm, const Eigen::Ref<const Eigen::MatrixXd>& H,
             const Eigen::Ref<const Eigen::VectorXd>& g,
             const Eigen::Ref<const Eigen::MatrixXd>& A,
             const Eigen::Ref<const Eigen::VectorXd>& b,
             const Eigen::Ref<const Eigen::MatrixXd>& C,
             const Eigen::Ref<const Eigen::VectorXd>& lo,
             const Eigen::Ref<const Eigen::VectorXd>& up);

  bool solved() const;              // ProxSuite's status is PROXQP_SOLVED
  const char* status() const;       // its status, by name (PROXQP_MAX_ITER_REACHED, ...)
  int iterations() const;
  const Eigen::VectorXd& x() const;  // the primal point
  const Eigen::VectorXd& z() const;  // the inequality rows' duals (> 0 at up, < 0 at lo)
  void set_x(const Eigen::VectorXd& x);  // the next warm start starts from x

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wbc
