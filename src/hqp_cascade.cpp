// The hqp cascade over ProxSuite's dense QP (see hqp_cascade.hpp).
#include "hqp_cascade.hpp"

#include <Eigen/QR>
#include <cmath>
#include <stdexcept>

#include "dense_qp.hpp"
#include "hqp_level.hpp"

namespace wbc {

namespace {

constexpr double kLeastViolationEpsilon = 1e-6;  // the 1e-6 |z|^2 of the least violation
constexpr double kViolatedRow = 1e-6;            // |slack| above: the row cannot hold

DenseQPSettings level_settings(const HqpSettings& s) {
  // a level's Hessian is singular by nature (a level rarely fills the remaining freedom): the
  // default 1e-4 test for unboundedness gives false verdicts, keep it strict
  return DenseQPSettings{s.eps_abs, s.max_iter, s.eps_dual_infeasibility};
}

struct LevelSolution {
  Eigen::VectorXd z;
  bool ok = false;
  std::string status;
  int iterations = -1;
};

}  // namespace

struct HqpCascade::Workspace {
  Workspace(Eigen::Index nz, Eigen::Index m_in, Eigen::Index n_slack, const HqpSettings& s)
      : nz(nz),
        H(RowMatrix::Zero(nz + n_slack, nz + n_slack)),
        g(Eigen::VectorXd::Zero(nz + n_slack)),
        C(RowMatrix::Zero(m_in, nz + n_slack)),
        lo(Eigen::VectorXd::Zero(m_in)),
        up(Eigen::VectorXd::Zero(m_in)),
        qp(nz + n_slack, 0, m_in, level_settings(s)) {}

  // The level's point: the fast path, else its QP (cold or warm), polished (the module's text).
  LevelSolution solve(const HqpSettings& s) {
    const Eigen::Index nv = H.rows();
    const RowMatrix no_rows(0, nv);
    const Eigen::VectorXd no_values(0);
    const LevelQP level{H, g, no_rows, no_values, C, lo, up};
    LevelSolution out;
    if (s.fast_path && equality_optimum(level, out.z)) {
      out.ok = true;
      out.status = "solved";
      return out;
    }
    const DenseQP* used = &qp;
    std::unique_ptr<DenseQP> cold;
    if (!initialised || !last_ok) {
      // cold: first solve, or the previous result is no solution (infeasible or cut off at
      // max_iter), from which a warm start can take seconds instead of microseconds
      qp.solve(false, H, g, no_rows, no_values, C, lo, up);
      initialised = true;
    } else {
      qp.solve(true, H, g, no_rows, no_values, C, lo, up);
      if (!qp.solved()) {  // a misleading warm start: once more, cold
        cold = std::make_unique<DenseQP>(nv, 0, C.rows(), level_settings(s));
        cold->solve(false, H, g, no_rows, no_values, C, lo, up);
        if (cold->solved()) {
          qp.set_x(cold->x());  // the next warm start starts from here
          used = cold.get();
        }
      }
    }
    out.ok = used->solved();
    last_ok = out.ok;
    out.status = used->status();
    out.iterations = used->iterations();
    out.z = used->x();
    if (out.ok && s.polish) {
      const Eigen::VectorXd dual = C.rows() ? used->z() : Eigen::VectorXd(0);
      Eigen::VectorXd polished;
      if (polish_on_active_set(level, dual, s.active_dual_tolerance, polished)) out.z = polished;
    }
    return out;
  }

  // The point of least inequality violation over (z, s): min 1/2 eps |z|^2 + 1/2 |s|^2 s.t.
  // lo <= C z - s <= up, always feasible; s holds each row's violation.
  void least_violation(Eigen::VectorXd& z, Eigen::VectorXd& slack) const {
    const Eigen::Index nv = H.rows(), m = C.rows();
    Eigen::MatrixXd Hd = Eigen::MatrixXd::Identity(nv + m, nv + m);
    Hd.topLeftCorner(nv, nv) *= kLeastViolationEpsilon;
    Eigen::MatrixXd Cd(m, nv + m);
    Cd.leftCols(nv) = C;
    Cd.rightCols(m) = -Eigen::MatrixXd::Identity(m, m);
    DenseQP diag(nv + m, 0, m, DenseQPSettings{1e-7, 500, 1e-4});
    diag.solve(false, Hd, Eigen::VectorXd::Zero(nv + m), Eigen::MatrixXd(0, nv + m),
               Eigen::VectorXd(0), Cd, lo, up);
    z = diag.x().head(nv);
    slack = diag.x().tail(m);
  }

  Eigen::Index nz;
  RowMatrix H;
  Eigen::VectorXd g;
  RowMatrix C;
  Eigen::VectorXd lo, up;
  DenseQP qp;
  bool initialised = false;
  bool last_ok = false;  // the workspace holds a solution to warm-start from
};

HqpCascade::HqpCascade(const HqpSettings& s) : settings(s) {}
HqpCascade::~HqpCascade() = default;

void HqpCascade::reset() { workspaces_.clear(); }

HqpCascade::Workspace& HqpCascade::workspace(std::size_t level, Eigen::Index nz,
                                             Eigen::Index m_in, Eigen::Index n_slack) {
  auto& slot = workspaces_[{level, nz}];
  if (!slot) slot = std::make_unique<Workspace>(nz, m_in, n_slack, settings);
  return *slot;
}

namespace {

// The bounds a level keeps for the levels below: [min(l, C x) - r, max(u, C x) + r].
struct KeptRows {
  const double* C;
  Eigen::Index rows;
  Eigen::VectorXd lower, upper;
};

// Z <- the null space of A Z within Z (identity: Z is I); throws if A Z is not finite.
void restrict_null_space(const RowMatrix& AZ, bool& identity, RowMatrix& Z, double tolerance) {
  RowMatrix next;
  if (!null_space_update(AZ, identity ? nullptr : &Z, tolerance, next))
    throw std::domain_error("SVD did not converge");  // rows that are not finite
  Z = std::move(next);
  identity = false;
}

}  // namespace

bool HqpCascade::solve(const ProblemView& p, Eigen::VectorXd& x,
                       std::vector<LevelReport>& reports) {
  reports.clear();
  const Eigen::Index n = p.n;
  const LevelRowsView& hard = p.hard;
  x = Eigen::VectorXd::Zero(n);
  RowMatrix Z;           // the null-space basis above (n, nz), unless identity
  bool identity = true;  // no row constrains x yet
  Eigen::Index nz = n;
  if (hard.m_eq) {  // the hard equalities (dynamics): their least-norm solution, their null space
    const RowMatrix A = hard.A_rows();
    x = Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd>(A).solve(hard.b_vec());
    restrict_null_space(A, identity, Z, settings.rank_tolerance);
    nz = Z.cols();
  }
  std::vector<KeptRows> kept;
  bool solved_once = false;
  Eigen::Index m_kept = 0;  // inequality rows kept from the levels above
  const std::size_t levels = p.levels.size();
  for (std::size_t k = 0; k < levels; ++k) {
    const LevelRowsView& lv = p.levels[k];
    LevelReport report;
    RowMatrix AZ;  // the level's rows in the null space above, once computed
    bool have_AZ = false;
    if (nz > 0) {
      Workspace& w = workspace(k, nz, hard.m_in + m_kept + lv.m_in, lv.m_in);
      std::vector<InequalityRows> rows;  // the hard ones, then those kept from above
      rows.reserve(kept.size() + 1);
      rows.push_back(InequalityRows{hard.C_rows(), hard.lower_vec(), hard.upper_vec()});
      for (const KeptRows& r : kept)
        rows.push_back(InequalityRows{Eigen::Map<const RowMatrix>(r.C, r.rows, n), r.lower,
                                      r.upper});
      const LevelRowsIn own{lv.A_rows(), lv.b_vec(), lv.w_eq_vec(),
                            InequalityRows{lv.C_rows(), lv.lower_vec(), lv.upper_vec()},
                            lv.w_in_vec()};
      assemble_level(x, identity ? nullptr : &Z, own, rows.data(), rows.size(), solved_once,
                     settings.regularization, w.H, w.g, w.C, w.lo, w.up, AZ);
      have_AZ = true;
      LevelSolution sol = w.solve(settings);
      report.iterations = sol.iterations;
      report.status = sol.status;
      bool ok = sol.ok;
      if (!ok && !solved_once) {  // the rows may truly conflict: which ones?
        w.least_violation(sol.z, report.slack);
        const bool violated = (report.slack.array().abs() > kViolatedRow).any();
        if (!settings.relax_infeasible || !violated) {
          report.outcome = LevelOutcome::FAILED;
          reports.push_back(std::move(report));
          return false;
        }
        report.outcome = LevelOutcome::RELAXED;  // the least violation, and on to the next
        ok = true;
      } else {
        report.outcome = !ok ? LevelOutcome::HELD
                             : (sol.iterations < 0 ? LevelOutcome::FAST_PATH : LevelOutcome::QP);
      }
      if (ok) {
        if (identity) x += sol.z.head(nz);
        else x += Z * sol.z.head(nz);
        solved_once = true;
      }
      // not ok: y = 0 holds every row above by construction (their bounds were widened to hold
      // at x), so the level is feasible and the verdict numerical; it contributes nothing
    }
    reports.push_back(std::move(report));
    if (lv.m_in) {
      const Eigen::VectorXd cx = lv.C_rows() * x;
      kept.push_back(KeptRows{lv.C, lv.m_in,
                              lv.lower_vec().cwiseMin(cx).array() - settings.relaxation,
                              lv.upper_vec().cwiseMax(cx).array() + settings.relaxation});
      m_kept += lv.m_in;
    }
    // the last level's null space is of no use: no level below needs it
    if (k + 1 < levels && lv.m_eq && nz > 0) {
      if (!have_AZ) AZ = identity ? RowMatrix(lv.A_rows()) : RowMatrix(lv.A_rows() * Z);
      restrict_null_space(AZ, identity, Z, settings.rank_tolerance);
      nz = Z.cols();
    }
  }
  return true;
}

}  // namespace wbc
