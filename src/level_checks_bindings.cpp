// The checks of a tick's solution, compiled: each level's residuals (wbc.solvers.base.Solver.solve,
// wbc.problem.LevelRows.residual) and the singular values of level 1's unit rows
// (wbc.controller.level_rank, Solanes 4.6.2), with the Jacobi sweeps of src/nullspace.cpp.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <string>
#include <tuple>
#include <vector>

#include "bindings.hpp"
#include "nullspace.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Array = nb::ndarray<nb::numpy, double>;
// One level's rows: (A (m_eq, n), b (m_eq,), C (m_in, n), lower (m_in,), upper (m_in,)).
using Level = std::tuple<In, In, In, In, In>;

// np.maximum: NaN if either is NaN.
double np_maximum(double a, double b) {
  if (std::isnan(a) || std::isnan(b)) return std::nan("");
  return a > b ? a : b;
}

[[noreturn]] void shape_error(std::size_t level, const char* what) {
  throw nb::value_error(
      ("level_residuals: level " + std::to_string(level) + ": " + what).c_str());
}

// sqrt(r . r) of r = A x - b, and of the violation max(0, C x - upper, lower - C x).
std::tuple<double, double> residual(std::size_t k, const Level& level, const double* x,
                                    std::size_t n) {
  const auto& [A, b, C, lower, upper] = level;
  const std::size_t m_eq = A.ndim() == 2 ? A.shape(0) : 0;
  const std::size_t m_in = C.ndim() == 2 ? C.shape(0) : 0;
  if ((m_eq && A.shape(1) != n) || b.size() != m_eq) shape_error(k, "A must be (m, n), b (m,)");
  if ((m_in && C.shape(1) != n) || lower.size() != m_in || upper.size() != m_in)
    shape_error(k, "C must be (m, n), lower and upper (m,)");
  double eq = 0.0, in = 0.0;
  for (std::size_t i = 0; i < m_eq; ++i) {
    double r = 0.0;
    for (std::size_t j = 0; j < n; ++j) r += A.data()[i * n + j] * x[j];
    r -= b.data()[i];
    eq += r * r;
  }
  for (std::size_t i = 0; i < m_in; ++i) {
    double cx = 0.0;
    for (std::size_t j = 0; j < n; ++j) cx += C.data()[i * n + j] * x[j];
    const double above = cx - upper.data()[i], below = lower.data()[i] - cx;
    const double v = np_maximum(0.0, np_maximum(above, below));
    in += v * v;
  }
  return {std::sqrt(eq), std::sqrt(in)};
}

void bind_level_checks(nb::module_& m) {
  m.def(
      "level_residuals",
      [](const std::vector<Level>& levels, In x) {
        std::vector<std::tuple<double, double>> out;
        out.reserve(levels.size());
        for (std::size_t k = 0; k < levels.size(); ++k)
          out.push_back(residual(k, levels[k], x.data(), x.size()));
        return out;
      },
      nb::arg("levels"), nb::arg("x"),
      "(||A x - b||, ||max(0, C x - upper, lower - C x)||) of each level (A, b, C, lower, "
      "upper) at a finite x, C-contiguous float64 rows (wbc.problem.LevelRows.residual).");
  m.def(
      "singular_values",
      [](In A) {
        if (A.ndim() != 2) throw nb::value_error("singular_values: A must be 2-D (m, n)");
        const std::size_t m_rows = A.shape(0), n = A.shape(1), k = std::min(m_rows, n);
        auto* s = new double[k ? k : 1];
        nb::capsule owner(s, [](void* p) noexcept { delete[] static_cast<double*>(p); });
        if (!singular_values(A.data(), m_rows, n, s))
          throw nb::value_error("singular_values: the Jacobi sweeps did not converge");
        const std::size_t shape[1] = {k};
        return Array(s, 1, shape, owner);
      },
      nb::arg("A"), nb::rv_policy::move,
      "The min(m, n) singular values of A (m, n), largest first (one-sided Jacobi, no LAPACK).");
}

}  // namespace

WBC_CORE_PART(level_checks, bind_level_checks);

}  // namespace wbc
