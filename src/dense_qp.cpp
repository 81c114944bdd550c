// ProxSuite's dense QP behind DenseQP (see dense_qp.hpp): its set-up; the iterations are in
// dense_qp_solve.cpp (dense_qp_impl.hpp says why).
#include "dense_qp_impl.hpp"

namespace wbc {

namespace pq = proxsuite::proxqp;

DenseQP::DenseQP(Eigen::Index n, Eigen::Index n_eq, Eigen::Index n_in,
                 const DenseQPSettings& s)
    : impl_(std::make_unique<Impl>(n, n_eq, n_in)) {
  auto& settings = impl_->qp.settings;
  settings.eps_abs = s.eps_abs;
  settings.eps_rel = 0.0;
  settings.max_iter = s.max_iter;
  settings.eps_dual_inf = s.eps_dual_inf;
  settings.verbose = false;
}

DenseQP::~DenseQP() = default;

void DenseQP::solve(bool warm, const Eigen::Ref<const Eigen::MatrixXd>& H,
                    const Eigen::Ref<const Eigen::VectorXd>& g,
                    const Eigen::Ref<const Eigen::MatrixXd>& A,
                    const Eigen::Ref<const Eigen::VectorXd>& b,
                    const Eigen::Ref<const Eigen::MatrixXd>& C,
                    const Eigen::Ref<const Eigen::VectorXd>& lo,
                    const Eigen::Ref<const Eigen::VectorXd>& up) {
  using proxsuite::nullopt;
  using Mat = proxsuite::optional<pq::dense::MatRef<double>>;
  using Vec = proxsuite::optional<pq::dense::VecRef<double>>;
  auto& qp = impl_->qp;
  const bool eq = A.rows() > 0, in = C.rows() > 0;
  const Mat A_opt = eq ? Mat(A) : Mat(nullopt), C_opt = in ? Mat(C) : Mat(nullopt);
  const Vec b_opt = eq ? Vec(b) : Vec(nullopt), lo_opt = in ? Vec(lo) : Vec(nullopt),
            up_opt = in ? Vec(up) : Vec(nullopt);
  if (warm) {
    qp.settings.initial_guess = pq::InitialGuessStatus::WARM_START_WITH_PREVIOUS_RESULT;
    qp.update(H, g, A_opt, b_opt, C_opt, lo_opt, up_opt);
  } else {
    qp.settings.initial_guess = pq::InitialGuessStatus::EQUALITY_CONSTRAINED_INITIAL_GUESS;
    qp.init(H, g, A_opt, b_opt, C_opt, lo_opt, up_opt);
  }
  solve_prepared(qp);
}

bool DenseQP::solved() const {
  return impl_->qp.results.info.status == pq::QPSolverOutput::PROXQP_SOLVED;
}

const char* DenseQP::status() const {
  switch (impl_->qp.results.info.status) {
    case pq::QPSolverOutput::PROXQP_SOLVED: return "PROXQP_SOLVED";
    case pq::QPSolverOutput::PROXQP_MAX_ITER_REACHED: return "PROXQP_MAX_ITER_REACHED";
    case pq::QPSolverOutput::PROXQP_PRIMAL_INFEASIBLE: return "PROXQP_PRIMAL_INFEASIBLE";
    case pq::QPSolverOutput::PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE:
      return "PROXQP_SOLVED_CLOSEST_PRIMAL_FEASIBLE";
    case pq::QPSolverOutput::PROXQP_DUAL_INFEASIBLE: return "PROXQP_DUAL_INFEASIBLE";
    case pq::QPSolverOutput::PROXQP_NOT_RUN: return "PROXQP_NOT_RUN";
  }
  return "PROXQP_UNKNOWN";
}

int DenseQP::iterations() const { return static_cast<int>(impl_->qp.results.info.iter); }

const Eigen::VectorXd& DenseQP::x() const { return impl_->qp.results.x; }

const Eigen::VectorXd& DenseQP::z() const { return impl_->qp.results.z; }

void DenseQP::set_x(const Eigen::VectorXd& x) { impl_->qp.results.x = x; }

}  // namespace wbc
