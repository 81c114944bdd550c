// The fast path and the polish of one hqp level (see hqp_level.hpp).
#include "hqp_level.hpp"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <cmath>
#include <vector>

namespace wbc {

namespace {

// A row's violation above this times (1 + |C x|) is not round-off: the polish holds the row.
constexpr double kActiveSetRoundOff = 1e-12;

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
  // the active inequality rows, in order, and the side each is held at (+1 upper, -1 lower)
  std::vector<Eigen::Index> active;
  std::vector<double> side;
  active.reserve(static_cast<std::size_t>(m_in));
  side.reserve(static_cast<std::size_t>(m_in));
  for (Eigen::Index i = 0; i < m_in; ++i)
    if (dual_in[i] > tol || dual_in[i] < -tol) {
      active.push_back(i);
      side.push_back(dual_in[i] > tol ? 1.0 : -1.0);
    }

  // From the QP's guess, steps of a primal-dual active-set method: a row whose multiplier comes
  // out of the KKT solve with the wrong sign (pulling the point away from its bound) is not
  // active at the optimum and is dropped; a row the point violates is added at that bound. The
  // QP's duals are only as fine as its tolerance, too coarse on a degenerate level to tell which
  // rows hold with a zero multiplier. A guess that needs more steps than this is not polished.
  const int max_steps = 2 * static_cast<int>(m_in) + 4;
  bool settled = false;
  for (int step = 0; step < max_steps && !settled; ++step) {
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
      rhs[row] = side[r] > 0.0 ? qp.up[i] : qp.lo[i];
    }
    K.topRightCorner(nv, m) = K.bottomLeftCorner(m, nv).transpose();

    const Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> cod(K);
    const Eigen::VectorXd solution = cod.solve(rhs);
    x = solution.head(nv);
    if (!x.allFinite()) return false;
    // H x + g + Aa^T l = 0: an active row's multiplier l has the sign of its side at an optimum
    std::size_t wrong = active.size();
    double most_wrong = -tol;
    for (std::size_t r = 0; r < active.size(); ++r) {
      const Eigen::Index k = nv + m_eq + static_cast<Eigen::Index>(r);
      if (side[r] * solution[k] < most_wrong) {
        most_wrong = side[r] * solution[k];
        wrong = r;
      }
    }
    if (wrong < active.size()) {
      active.erase(active.begin() + static_cast<std::ptrdiff_t>(wrong));
      side.erase(side.begin() + static_cast<std::ptrdiff_t>(wrong));
      continue;
    }
    // the row the point violates most (beyond round-off), if any, joins at that bound
    Eigen::Index violated = -1;
    double worst = 0.0, violated_side = 0.0;
    const Eigen::VectorXd cx = qp.C * x;
    for (Eigen::Index i = 0; i < m_in; ++i) {
      const double scale = kActiveSetRoundOff * (1.0 + std::abs(cx[i]));
      const double above = (cx[i] - qp.up[i]) / scale, below = (qp.lo[i] - cx[i]) / scale;
      if (above > 1.0 && above > worst) {
        worst = above;
        violated = i;
        violated_side = 1.0;
      } else if (below > 1.0 && below > worst) {
        worst = below;
        violated = i;
        violated_side = -1.0;
      }
    }
    if (violated < 0) {
      settled = true;
    } else {
      active.push_back(violated);
      side.push_back(violated_side);
    }
  }
  if (!settled) return false;
  if (!x.allFinite()) return false;
  if (!rows_hold(qp, x, 1e-7)) return false;
  if (m_eq) {
    const Eigen::VectorXd r = qp.A * x - qp.b;
    for (Eigen::Index i = 0; i < m_eq; ++i)
      if (std::abs(r[i]) > 1e-7 * (1.0 + std::abs(qp.b[i]))) return false;
  }
  return true;
}

void assemble_level(const Eigen::Ref<const Eigen::VectorXd>& x, const RowMatrix* Z,
                    const LevelRowsIn& level, const InequalityRows* kept, std::size_t kept_count,
                    bool keep_feasible, double eps, Eigen::Ref<RowMatrix> H,
                    Eigen::Ref<Eigen::VectorXd> g, Eigen::Ref<RowMatrix> C,
                    Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> up,
                    RowMatrix& AZ) {
  const Eigen::Index n = x.size(), nz = Z ? Z->cols() : n, m_own = level.own.C.rows();
  // the objective: H = (A Z)^T W (A Z) + eps I, g = -(A Z)^T W (b - A x); slacks: diag(w_in)
  AZ = Z ? RowMatrix(level.A * *Z) : RowMatrix(level.A);
  const RowMatrix AZw = level.w_eq.asDiagonal() * AZ;
  H.setZero();
  H.topLeftCorner(nz, nz).noalias() = AZ.transpose() * AZw;
  H.topLeftCorner(nz, nz).diagonal().array() += eps;
  H.bottomRightCorner(m_own, m_own).diagonal() = level.w_in;
  g.setZero();
  g.head(nz).noalias() = -(AZw.transpose() * (level.b - level.A * x));
  // the inequality rows in y: the kept ones first (hard, then the levels above), then the own
  C.setZero();
  Eigen::Index r = 0;
  for (std::size_t k = 0; k < kept_count; ++k) {
    const InequalityRows& rows = kept[k];
    const Eigen::Index m = rows.C.rows();
    const Eigen::VectorXd cx = rows.C * x;
    if (Z)
      C.block(r, 0, m, nz).noalias() = rows.C * *Z;
    else
      C.block(r, 0, m, nz) = rows.C;
    lo.segment(r, m) = rows.lower - cx;
    up.segment(r, m) = rows.upper - cx;
    if (keep_feasible) {  // x met these rows to the tolerance of a level above: keep y = 0
      lo.segment(r, m) = lo.segment(r, m).cwiseMin(0.0);
      up.segment(r, m) = up.segment(r, m).cwiseMax(0.0);
    }
    r += m;
  }
  if (m_own) {
    const Eigen::VectorXd cx = level.own.C * x;
    if (Z)
      C.block(r, 0, m_own, nz).noalias() = level.own.C * *Z;
    else
      C.block(r, 0, m_own, nz) = level.own.C;
    C.block(r, nz, m_own, m_own).diagonal().setConstant(-1.0);
    lo.segment(r, m_own) = level.own.lower - cx;
    up.segment(r, m_own) = level.own.upper - cx;
  }
}

bool null_space_update(const RowMatrix& AZ, const RowMatrix* Z, double rank_tolerance,
                       RowMatrix& Z_next) {
  if (!AZ.allFinite()) return false;
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(AZ, Eigen::ComputeFullV);
  const Eigen::VectorXd& s = svd.singularValues();
  Eigen::Index rank = 0;
  while (rank < s.size() && s[rank] > rank_tolerance) ++rank;
  const Eigen::Index nz = AZ.cols();
  const auto V_perp = svd.matrixV().rightCols(nz - rank);
  if (Z)
    Z_next.noalias() = *Z * V_perp;
  else
    Z_next = V_perp;
  return true;
}

}  // namespace wbc
