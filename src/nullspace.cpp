// The null-space recursion (nullspace.hpp): Solanes 2018, eq. 7-8, with truncated
// pseudoinverses from one-sided Jacobi SVDs.
#include "nullspace.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace wbc {

namespace {

using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using MatrixMap = Eigen::Map<RowMatrix>;
using ConstMatrixMap = Eigen::Map<const RowMatrix>;
using VectorMap = Eigen::Map<Eigen::VectorXd>;
using ConstVectorMap = Eigen::Map<const Eigen::VectorXd>;

constexpr double kEps = std::numeric_limits<double>::epsilon();
// Sweeps of the Jacobi SVD before it is declared not converged (it takes 3-7 on the matrices
// of a tick: the convergence is quadratic).
constexpr int kMaxSweeps = 60;

// `buffer` holding at least `size` values (grown, never shrunk: no allocation once warm).
double* sized(std::vector<double>& buffer, std::size_t size) {
  if (buffer.size() < size) buffer.resize(size);
  return buffer.data();
}

bool finite(double v) { return std::isfinite(v); }

}  // namespace

// One-sided (Hestenes) Jacobi: plane rotations make the `count` rows (each `length` long) of
// the row-major R pairwise orthogonal to round-off. Q (count, count), row-major, accumulates the
// rotations, R_out = Q^T R_in; norms2 (count) gets the squared norm of each row of R_out. So
// R_in = Q R_out is an SVD whose singular values are the row norms: the left singular vectors
// are the columns of Q and the right ones the rows of R_out divided by their norms.
//
// A pair is rotated when |r_i . r_j| > length eps |r_i| |r_j|; a row whose norm is below
// eps |R|_F (numerically zero: a rank deficiency) is not rotated. Returns false if kMaxSweeps
// sweeps still rotated.
bool orthogonalise_rows(double* R, std::size_t count, std::size_t length, double* Q,
                        double* norms2) {
  MatrixMap(Q, count, count).setIdentity();
  const double orthogonal = kEps * static_cast<double>(length);
  const double negligible =
      kEps * kEps * MatrixMap(R, count, length).squaredNorm();  // (eps |R|_F)^2
  for (int sweep = 0; sweep < kMaxSweeps; ++sweep) {
    for (std::size_t i = 0; i < count; ++i)
      norms2[i] = ConstVectorMap(R + i * length, length).squaredNorm();
    bool rotated = false;
    for (std::size_t i = 0; i + 1 < count; ++i) {
      for (std::size_t j = i + 1; j < count; ++j) {
        double* ri = R + i * length;
        double* rj = R + j * length;
        const double a = norms2[i], b = norms2[j];
        if (a <= negligible || b <= negligible) continue;
        double g = 0.0;
        for (std::size_t k = 0; k < length; ++k) g += ri[k] * rj[k];
        if (std::abs(g) <= orthogonal * std::sqrt(a) * std::sqrt(b)) continue;
        rotated = true;
        // the rotation [c -s; s c] that diagonalises [a g; g b], the smaller angle
        const double zeta = (b - a) / (2.0 * g);
        const double t =
            (zeta >= 0.0 ? 1.0 : -1.0) / (std::abs(zeta) + std::sqrt(1.0 + zeta * zeta));
        const double c = 1.0 / std::sqrt(1.0 + t * t), s = c * t;
        for (std::size_t k = 0; k < length; ++k) {
          const double u = ri[k], v = rj[k];
          ri[k] = c * u - s * v;
          rj[k] = s * u + c * v;
        }
        for (std::size_t k = 0; k < count; ++k) {
          double* qk = Q + k * count;
          const double u = qk[i], v = qk[j];
          qk[i] = c * u - s * v;
          qk[j] = s * u + c * v;
        }
        norms2[i] = a - t * g;  // updated in closed form within the sweep, recomputed after it
        norms2[j] = b + t * g;
      }
    }
    if (!rotated) return true;
  }
  return false;
}

bool singular_values(const double* A, std::size_t m, std::size_t n, double* s) {
  const std::size_t count = std::min(m, n), length = std::max(m, n);
  if (count == 0) return true;
  thread_local std::vector<double> R, Q, norms2;
  double* r = sized(R, count * length);
  if (m <= n) {
    std::copy(A, A + m * n, r);
  } else {  // the rows of A^T: the same singular values
    for (std::size_t i = 0; i < m; ++i)
      for (std::size_t j = 0; j < n; ++j) r[j * m + i] = A[i * n + j];
  }
  double* q = sized(Q, count * count);
  double* w = sized(norms2, count);
  if (!orthogonalise_rows(r, count, length, q, w)) return false;
  for (std::size_t i = 0; i < count; ++i) s[i] = std::sqrt(w[i]);
  std::sort(s, s + count, [](double x, double y) { return x > y; });
  return true;
}

SvdNotConverged::SvdNotConverged(std::size_t group_index)
    : std::runtime_error("the SVD of group " + std::to_string(group_index) +
                         " did not converge in " + std::to_string(kMaxSweeps) + " Jacobi sweeps"),
      group(group_index) {}

NullspaceCore::NullspaceCore(std::size_t n, double singular_value_tolerance)
    : n_(n), tol_(singular_value_tolerance) {
  if (!(singular_value_tolerance > 0.0))
    throw std::invalid_argument("NullspaceCore: singular_value_tolerance must be > 0");
  N_.resize(n * n);
}

bool NullspaceCore::solve(const EqualityRows* groups, std::size_t count, double* x_out,
                          std::size_t* ranks, NonFiniteRows& bad) {
  const std::size_t n = n_;
  // NaN or inf rows are refused before any factorisation sees them
  for (std::size_t g = 0; g < count; ++g) {
    const EqualityRows& rows = groups[g];
    bad.rows.clear();
    for (std::size_t r = 0; r < rows.rows; ++r) {
      bool ok = finite(rows.b[r]);
      for (std::size_t c = 0; ok && c < n; ++c) ok = finite(rows.A[r * n + c]);
      if (!ok) bad.rows.push_back(r);
    }
    if (!bad.rows.empty()) {
      bad.group = g;
      return false;
    }
  }

  VectorMap x(x_out, n);
  x.setZero();  // x_0 = 0
  MatrixMap N(N_.data(), n, n);
  bool N_is_identity = true;  // N_0 = I, and A I is A exactly
  for (std::size_t g = 0; g < count; ++g) {
    const EqualityRows& rows = groups[g];
    const std::size_t m = rows.rows;
    ranks[g] = 0;
    if (m == 0) continue;

    // the weighted rows W^(1/2) A_i, W^(1/2) b_i
    MatrixMap A(sized(A_, m * n), m, n);
    VectorMap b(sized(b_, m), m);
    const ConstMatrixMap A_in(rows.A, m, n);
    const ConstVectorMap b_in(rows.b, m);
    if (rows.w) {
      for (std::size_t r = 0; r < m; ++r) {
        const double sqrt_w = std::sqrt(rows.w[r]);
        A.row(r) = A_in.row(r) * sqrt_w;
        b[r] = b_in[r] * sqrt_w;
      }
    } else {
      A = A_in;
      b = b_in;
    }
    MatrixMap AN(sized(AN_, m * n), m, n);  // A_i N_{i-1}
    if (N_is_identity)
      AN = A;
    else
      AN.noalias() = A * N;

    // SVD A_i N_{i-1} = U diag(s) V^T by orthogonalising its rows (m <= n: U = Q, V^T the
    // normalised rows) or its columns (m > n: V = Q, U^T the normalised rows)
    const bool wide = m <= n;
    const std::size_t k = wide ? m : n, length = wide ? n : m;
    MatrixMap R(sized(R_, k * length), k, length);
    if (wide)
      R = AN;
    else
      R = AN.transpose();
    double* Q_data = sized(Q_, k * k);
    double* norms2 = sized(norms2_, k);
    if (!orthogonalise_rows(R.data(), k, length, Q_data, norms2)) throw SvdNotConverged(g);
    const MatrixMap Q(Q_data, k, k);

    // (A_i N_{i-1})^+ (b_i - A_i x_{i-1}) = sum over s_j > tol of v_j (u_j . residual) / s_j
    VectorMap residual(sized(residual_, m), m);
    residual.noalias() = b - A * x;
    MatrixMap V(sized(V_, k * n), k, n);  // the kept v_j^T, first `rank` rows
    VectorMap coef(sized(coef_, k), k);
    std::size_t rank = 0;
    for (std::size_t j = 0; j < k; ++j) {
      const double s = std::sqrt(norms2[j]);
      if (!(s > tol_)) continue;
      if (wide) {
        V.row(rank) = R.row(j) / s;
        coef[rank] = Q.col(j).dot(residual) / s;
      } else {
        V.row(rank) = Q.col(j).transpose();
        coef[rank] = R.row(j).transpose().dot(residual) / s / s;
      }
      ++rank;
    }
    ranks[g] = rank;
    if (rank == 0) continue;
    const auto V_kept = V.topRows(rank);
    x.noalias() += V_kept.transpose() * coef.head(rank);  // eq. 7

    // eq. 8, with (A_i N_{i-1})^+ (A_i N_{i-1}) = V_r V_r^T; the last group's is not needed
    if (g + 1 < count) {
      if (N_is_identity) {
        N.setIdentity();
        N_is_identity = false;
      }
      N.noalias() -= V_kept.transpose() * V_kept;
    }
  }
  return true;
}

}  // namespace wbc
