// The residuals and the rank check of one group of a tick's rows (see problem_rows.hpp).
#include "problem_rows.hpp"

#include <cmath>
#include <limits>
#include <vector>

#include "nullspace.hpp"  // singular_values

namespace wbc {

namespace {

// np.maximum: NaN if either is NaN.
double np_maximum(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::nan("");
  return a > b ? a : b;
}

}  // namespace

void rows_residual(const LevelRowsView& rows, const double* x, double& eq, double& in) {
  const Eigen::Index n = rows.n;
  double sum_eq = 0.0, sum_in = 0.0;
  for (Eigen::Index i = 0; i < rows.m_eq; ++i) {
    double r = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) r += rows.A[i * n + j] * x[j];
    r -= rows.b[i];
    sum_eq += r * r;
  }
  for (Eigen::Index i = 0; i < rows.m_in; ++i) {
    double cx = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) cx += rows.C[i * n + j] * x[j];
    const double v = np_maximum(0.0, np_maximum(cx - rows.upper[i], rows.lower[i] - cx));
    sum_in += v * v;
  }
  eq = std::sqrt(sum_eq);
  in = std::sqrt(sum_in);
}

bool unit_rows_rank(const LevelRowsView& rows, double tolerance, RowsRank& out) {
  const Eigen::Index n = rows.n;
  std::vector<double> unit;  // the rows that are not zero, at unit norm (row-major)
  unit.reserve(static_cast<std::size_t>(rows.m_eq * n));
  Eigen::Index m = 0;
  for (Eigen::Index i = 0; i < rows.m_eq; ++i) {
    const double* a = rows.A + i * n;
    double norm2 = 0.0;
    for (Eigen::Index j = 0; j < n; ++j) norm2 += a[j] * a[j];
    const double norm = std::sqrt(norm2);
    if (!(norm > 0.0)) continue;  // a zero row (an inactive inequality row, eq. 14), or NaN
    for (Eigen::Index j = 0; j < n; ++j) unit.push_back(a[j] / norm);
    ++m;
  }
  out.rows = static_cast<int>(m);
  if (m == 0) {
    out.rank = 0;
    out.smallest_singular_value = std::numeric_limits<double>::infinity();
    return true;
  }
  const Eigen::Index k = m < n ? m : n;
  std::vector<double> s(static_cast<std::size_t>(k));
  if (!singular_values(unit.data(), static_cast<std::size_t>(m), static_cast<std::size_t>(n),
                       s.data()))
    return false;
  int rank = 0;
  for (double value : s) rank += value > tolerance;
  out.rank = rank;
  out.smallest_singular_value = m <= n ? s.back() : 0.0;
  return true;
}

}  // namespace wbc
