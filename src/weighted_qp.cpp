// The weighted solver's QP over ProxSuite's dense QP (see weighted_qp.hpp).
#include "weighted_qp.hpp"

#include "dense_qp.hpp"
#include "hqp_level.hpp"

namespace wbc {

struct WeightedQP::Workspace {
  Workspace(Eigen::Index nz, Eigen::Index m_eq, Eigen::Index m_in, const WeightedSettings& s)
      : P(RowMatrix::Zero(nz, nz)),
        q(Eigen::VectorXd::Zero(nz)),
        A(RowMatrix::Zero(m_eq, nz)),
        b(Eigen::VectorXd::Zero(m_eq)),
        C(RowMatrix::Zero(m_in, nz)),
        lo(Eigen::VectorXd::Zero(m_in)),
        up(Eigen::VectorXd::Zero(m_in)),
        qp(nz, m_eq, m_in, DenseQPSettings{s.eps_abs, s.max_iter, s.eps_dual_infeasibility}) {}

  // The QP of the tick: the objective of every level, the hard rows, the levels' inequalities.
  void assemble(const ProblemView& p, double eps) {
    const Eigen::Index n = p.n;
    P.setZero();
    q.setZero();
    C.setZero();
    P.topLeftCorner(n, n).diagonal().setConstant(eps);
    const LevelRowsView& hard = p.hard;
    A.leftCols(n) = hard.A_rows();
    b = hard.b_vec();
    Eigen::Index row = 0, s = n;  // the next inequality row, the next slack
    C.block(row, 0, hard.m_in, n) = hard.C_rows();
    lo.segment(row, hard.m_in) = hard.lower_vec();
    up.segment(row, hard.m_in) = hard.upper_vec();
    row += hard.m_in;
    for (const LevelRowsView& lv : p.levels) {
      const Eigen::VectorXd w = lv.weight * lv.w_eq_vec().array();
      const RowMatrix Aw = w.asDiagonal() * lv.A_rows();  // omega W A
      P.topLeftCorner(n, n) += lv.A_rows().transpose() * Aw;
      q.head(n) -= Aw.transpose() * lv.b_vec();
      const Eigen::Index m = lv.m_in;
      if (!m) continue;
      P.block(s, s, m, m).diagonal() = lv.weight * lv.w_in_vec().array();
      C.block(row, 0, m, n) = lv.C_rows();
      C.block(row, s, m, m).diagonal().setConstant(-1.0);
      lo.segment(row, m) = lv.lower_vec();
      up.segment(row, m) = lv.upper_vec();
      row += m;
      s += m;
    }
  }

  RowMatrix P;
  Eigen::VectorXd q;
  RowMatrix A;
  Eigen::VectorXd b;
  RowMatrix C;
  Eigen::VectorXd lo, up;
  DenseQP qp;
  bool initialised = false;
  bool last_ok = false;
};

WeightedQP::WeightedQP(const WeightedSettings& s) : settings(s) {}
WeightedQP::~WeightedQP() = default;

void WeightedQP::reset() { workspace_.reset(); }

bool WeightedQP::solve(const ProblemView& p, Eigen::VectorXd& x) {
  Eigen::Index m_slack = 0;
  for (const LevelRowsView& lv : p.levels) m_slack += lv.m_in;
  const Eigen::Index nz = p.n + m_slack, m_eq = p.hard.m_eq, m_in = p.hard.m_in + m_slack;
  if (!workspace_ || workspace_->P.rows() != nz || workspace_->A.rows() != m_eq ||
      workspace_->C.rows() != m_in)
    workspace_ = std::make_unique<Workspace>(nz, m_eq, m_in, settings);
  Workspace& w = *workspace_;
  w.assemble(p, settings.regularization);

  DenseQP& qp = w.qp;
  qp.solve(w.initialised && w.last_ok, w.P, w.q, w.A, w.b, w.C, w.lo, w.up);
  w.initialised = true;
  const bool ok = qp.solved();
  w.last_ok = ok;
  status = qp.status();
  iterations = qp.iterations();
  Eigen::VectorXd z = qp.x();
  if (ok && settings.polish) {
    const LevelQP level{w.P, w.q, w.A, w.b, w.C, w.lo, w.up};
    const Eigen::VectorXd dual = m_in ? qp.z() : Eigen::VectorXd(0);
    Eigen::VectorXd polished;
    if (polish_on_active_set(level, dual, settings.active_dual_tolerance, polished)) z = polished;
  }
  x = z.head(p.n);
  return ok;
}

}  // namespace wbc
