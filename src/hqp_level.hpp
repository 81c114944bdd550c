// One level of the hqp cascade (src/hqp_cascade.hpp), the numerics around ProxSuite's solve:
//
//   min_z 1/2 z^T H z + g^T z   s.t.   A z = b,   lo <= C z <= up,
//
// over the level's variables z = (y, w) (the null-space coordinates y and the slacks w of the
// level's own inequality rows). ProxSuite solves it; the functions here are
//  - equality_optimum: the optimum when no inequality row is active, H z = -g (H is symmetric
//    positive definite: eps I on the null-space block, the slack weights on the slack block),
//    accepted only if every row lo <= C z <= up holds there (the fast path: no QP is needed);
//  - polish_on_active_set: the re-solve of the KKT system on ProxSuite's active set,
//
//      [ H    Aa^T ] [ z ]   [ -g ]
//      [ Aa   0    ] [ l ] = [ ba ],    Aa = [A; C_active],  ba = [b; the active bounds],
//
//    by a minimum-norm least-squares solve (rows whose multiplier has the wrong sign dropped) (complete orthogonal decomposition: a QR with column
//    pivoting, then a QR of the triangular factor's rows; on a consistent full-rank system it is
//    the unique solution, as numpy.linalg.lstsq's SVD solution is), accepted only if the point is
//    finite and holds every row to the slack 1e-7 (1 + |.|).
//
// The assembly of a level's QP in the null space above and the null-space update between levels
// (wbc.solvers.hqp.HqpSolver._solve) are here too:
//  - assemble_level: with x the solution so far and Z (n, nz) the null-space basis above,
//      H = (A Z)^T W (A Z) + eps I   (on the y block; the slack block diag(w_in)),
//      g = -(A Z)^T W (b - A x),
//      C = [C_kept Z, 0; C_own Z, -I],  lo/up = [l_kept - C_kept x; lower - C_own x], ...
//    the kept rows (the hard ones, then those kept from the levels above) widened to hold at
//    y = 0 once a level was solved;
//  - null_space_update: Z V_perp, V_perp the right singular vectors of A Z (a Jacobi SVD) with
//    singular values at or below the rank tolerance.
//
// No Pinocchio here; Eigen only. Matrices are row-major (C-ordered NumPy arrays).
#pragma once

#include <Eigen/Core>

namespace wbc {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The level's QP data: H (nv, nv), g (nv), A (m_eq, nv), b (m_eq), C (m_in, nv), lo, up (m_in).
struct LevelQP {
  Eigen::Ref<const RowMatrix> H;
  Eigen::Ref<const Eigen::VectorXd> g;
  Eigen::Ref<const RowMatrix> A;
  Eigen::Ref<const Eigen::VectorXd> b;
  Eigen::Ref<const RowMatrix> C;
  Eigen::Ref<const Eigen::VectorXd> lo;
  Eigen::Ref<const Eigen::VectorXd> up;
};

// z = -H^-1 g (Cholesky of H) into z (nv). Returns false, z unspecified, if H is not positive
// definite to round-off, z is not finite, or a row of C z leaves [lo, up] (no slack).
bool equality_optimum(const LevelQP& qp, Eigen::VectorXd& z);

// The KKT solve on the active set: row i of C is active at its upper bound if dual_in[i] > tol,
// at its lower bound if dual_in[i] < -tol. An active row whose multiplier in the solve has the
// wrong sign (below -tol, signed by its side) is not active at the optimum: the one most wrong
// is dropped and the system solved again, until every sign is right (a step of a primal
// active-set method from the QP's guess; its duals are too coarse on a degenerate level). Writes
// the point into x (nv) and returns true if it is finite, lo - s <= C x <= up + s with
// s = 1e-7 (1 + |C x|), and |A x - b| <= 1e-7 (1 + |b|); returns false otherwise (the caller
// keeps ProxSuite's point).
bool polish_on_active_set(const LevelQP& qp, const Eigen::Ref<const Eigen::VectorXd>& dual_in,
                          double tol, Eigen::VectorXd& x);

// One group of inequality rows lo <= C x <= up (C (m, n)).
struct InequalityRows {
  Eigen::Ref<const RowMatrix> C;
  Eigen::Ref<const Eigen::VectorXd> lower;
  Eigen::Ref<const Eigen::VectorXd> upper;
};

// A level's rows: A x = b with weights w_eq, and lower <= C x <= upper with slack weights w_in.
struct LevelRowsIn {
  Eigen::Ref<const RowMatrix> A;
  Eigen::Ref<const Eigen::VectorXd> b;
  Eigen::Ref<const Eigen::VectorXd> w_eq;
  InequalityRows own;
  Eigen::Ref<const Eigen::VectorXd> w_in;
};

// The level's QP over z = (y, w), y (nz) and w (m_own slacks), written into H (nv, nv), g (nv),
// C (m_kept + m_own, nv), lo and up, nv = nz + m_own. Z is the basis above (n, nz), or nullptr
// for the identity (nz = n). keep_feasible: widen the kept rows' bounds to hold at y = 0
// (lo <= 0 <= up; x met them to a level's tolerance). eps: the regularisation [-]. Returns A Z
// in AZ (m_eq, nz), for the null-space update.
void assemble_level(const Eigen::Ref<const Eigen::VectorXd>& x, const RowMatrix* Z,
                    const LevelRowsIn& level, const InequalityRows* kept, std::size_t kept_count,
                    bool keep_feasible, double eps, Eigen::Ref<RowMatrix> H,
                    Eigen::Ref<Eigen::VectorXd> g, Eigen::Ref<RowMatrix> C,
                    Eigen::Ref<Eigen::VectorXd> lo, Eigen::Ref<Eigen::VectorXd> up, RowMatrix& AZ);

// Z_next = Z V_perp (n, nz'), or V_perp (nz, nz') if Z is nullptr (the identity): V_perp the
// right singular vectors of AZ (m, nz) whose singular values are <= rank_tolerance (and those
// beyond min(m, nz)). Returns false, nothing written, if AZ holds a NaN or an infinity.
bool null_space_update(const RowMatrix& AZ, const RowMatrix* Z, double rank_tolerance,
                       RowMatrix& Z_next);

}  // namespace wbc
