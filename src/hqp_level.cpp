// The fast path and the polish of one hqp level (see hqp_level.hpp).
#include "hqp_level.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <cmath>
#include <vector>

namespace wbc {

namespace {

// Every row of C x within [lo - s, up + s], s = slack_scale (1 + |C x|) (0: no slack). A NaN
// bound or C x never counts as a violation (NumPy's comparisons with NaN are false).
bool rows_hold(const LevelQP& qp, const Eigen::VectorXd& x, double slack_scale) {
  if (qp.C.rows() == 0) return true;
  const Eigen::VectorXd cx = qp.C * x;
  for (Eigen::Index i = 0; i < cx.size(); ++i) {
    const double slack = slack_scale * (1.0 + std::abs(cx[i]));
    if (cx[i] > qp.up[i] + slack || cx[i] < qp.lo[i] - slack) return false;
  }
  return true;
}

}  // namespace

bool equality_optimum(const LevelQP& qp, Eigen::VectorXd& z) {
  const Eigen::LLT<RowMatrix> llt(qp.H);  // H z = -g, H positive definite
  if (llt.info() != Eigen::Success) return false;
  z = llt.solve(-qp.g);
  if (!rows_hold(qp, z, 0.0)) return false;
  return z.allFinite();
}

bool polish_on_active_set(const LevelQP& qp, const Eigen::Ref<const Eigen::VectorXd>& dual_in,
                          double tol, Eigen::VectorXd& x) {
  const Eigen::Index nv = qp.H.rows(), m_eq = qp.A.rows(), m_in = qp.C.rows();
  std::vector<Eigen::Index> active;  // the active inequality rows, in order
  active.reserve(static_cast<std::size_t>(m_in));
  for (Eigen::Index i = 0; i < m_in; ++i)
    if (dual_in[i] > tol || dual_in[i] < -tol) active.push_back(i);
  const Eigen::Index m = m_eq + static_cast<Eigen::Index>(active.size());

  // K = [H Aa^T; Aa 0], rhs = [-g; ba], Aa = [A; C_active], ba = [b; active bounds]
  Eigen::MatrixXd K = Eigen::MatrixXd::Zero(nv + m, nv + m);
  Eigen::VectorXd rhs(nv + m);
  K.topLeftCorner(nv, nv) = qp.H;
  rhs.head(nv) = -qp.g;
  K.block(nv, 0, m_eq, nv) = qp.A;
  rhs.segment(nv, m_eq) = qp.b;
  for (std::size_t r = 0; r < active.size(); ++r) {
    const Eigen::Index i = active[r], row = nv + m_eq + static_cast<Eigen::Index>(r);
    K.block(row, 0, 1, nv) = qp.C.row(i);
    rhs[row] = dual_in[i] > tol ? qp.up[i] : qp.lo[i];
  }
  K.topRightCorner(nv, m) = K.bottomLeftCorner(m, nv).transpose();

  const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(K);
  x = cod.solve(rhs).head(nv);
  if (!x.allFinite()) return false;
  if (!rows_hold(qp, x, 1e-7)) return false;
  if (m_eq) {
    const Eigen::VectorXd r = qp.A * x - qp.b;
    for (Eigen::Index i = 0; i < m_eq; ++i)
      if (std::abs(r[i]) > 1e-7 * (1.0 + std::abs(qp.b[i]))) return false;
  }
  return true;
}

}  // namespace wbc
