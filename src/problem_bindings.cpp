// The rows of a tick's problem as one object of wbc._core (problem_core.hpp): the residuals of
// every level at a solution and the rank check of Solanes 4.6.2, one call each.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "bindings.hpp"
#include "problem_core.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = RowsArray;
using Array = nb::ndarray<nb::numpy, double>;
// (A, b, w_eq, C, lower, upper, w_in, weight) of one group
using Group = std::tuple<In, In, In, In, In, In, In, double>;

[[noreturn]] void refuse(const std::string& where, const std::string& cause) {
  throw nb::value_error(("ProblemCore: " + where + ": " + cause).c_str());
}

std::size_t rows_of(const In& a, std::size_t n, const std::string& where, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != n)
    refuse(where, std::string(name) + " must be (rows, " + std::to_string(n) + "), not " +
                      shape_text(a));
  return a.shape(0);
}

void need_vector(const In& a, std::size_t m, const std::string& where, const char* name) {
  if (a.ndim() != 1 || a.shape(0) != m)
    refuse(where, std::string(name) + " must be (" + std::to_string(m) + ",), not " +
                      shape_text(a));
}

LevelRowsView group_view(ProblemCore& core, const Group& group, std::size_t n,
                         const std::string& where) {
  const auto& [A, b, w_eq, C, lower, upper, w_in, weight] = group;
  LevelRowsView v;
  v.n = static_cast<Eigen::Index>(n);
  const std::size_t m_eq = rows_of(A, n, where, "A"), m_in = rows_of(C, n, where, "C");
  need_vector(b, m_eq, where, "b");
  need_vector(w_eq, m_eq, where, "w_eq");
  need_vector(lower, m_in, where, "lower");
  need_vector(upper, m_in, where, "upper");
  need_vector(w_in, m_in, where, "w_in");
  v.m_eq = static_cast<Eigen::Index>(m_eq);
  v.m_in = static_cast<Eigen::Index>(m_in);
  v.A = A.data();
  v.b = b.data();
  v.w_eq = w_eq.data();
  v.C = C.data();
  v.lower = lower.data();
  v.upper = upper.data();
  v.w_in = w_in.data();
  v.weight = weight;
  for (const In& a : {A, b, w_eq, C, lower, upper, w_in}) core.arrays.push_back(a);
  return v;
}

void bind_problem(nb::module_& m) {
  nb::class_<ProblemCore>(m, "ProblemCore",
                          "The rows of a tick's problem (wbc.solvers.problem.Problem) read in place by "
                          "the compiled solvers (src/problem_rows.hpp).")
      .def(
          "__init__",
          [](ProblemCore* self, std::size_t n, const Group& hard, const std::vector<Group>& levels) {
            new (self) ProblemCore();
            self->view.n = static_cast<Eigen::Index>(n);
            self->view.hard = group_view(*self, hard, n, "hard");
            for (std::size_t k = 0; k < levels.size(); ++k)
              self->view.levels.push_back(
                  group_view(*self, levels[k], n, "level " + std::to_string(k + 1)));
          },
          nb::arg("n"), nb::arg("hard").noconvert(), nb::arg("levels").noconvert(),
          "From the problem's size n and its groups (A, b, w_eq, C, lower, upper, w_in, weight): "
          "the hard rows, then the levels; float64 C-contiguous arrays, kept and read in place.")
      .def_prop_ro("n", [](const ProblemCore& c) { return c.view.n; })
      .def(
          "residuals",
          [](const ProblemCore& c, In x) {
            if (x.ndim() != 1 || x.shape(0) != static_cast<std::size_t>(c.view.n))
              refuse("residuals", "x must be (" + std::to_string(c.view.n) + ",), not " +
                                      shape_text(x));
            const std::size_t groups = c.view.levels.size() + 1;
            auto* out = new double[2 * groups];
            nb::capsule owner(out, [](void* p) noexcept { delete[] static_cast<double*>(p); });
            for (std::size_t k = 0; k < groups; ++k) {
              const LevelRowsView& rows = k + 1 < groups ? c.view.levels[k] : c.view.hard;
              rows_residual(rows, x.data(), out[2 * k], out[2 * k + 1]);
            }
            const std::size_t shape[2] = {groups, 2};
            return Array(out, 2, shape, owner);
          },
          nb::arg("x"), nb::rv_policy::move,
          "(||A x - b||, ||max(0, C x - upper, lower - C x)||) of every level, then of the hard "
          "rows, as an array (levels + 1, 2), at a finite x (wbc.solvers.problem.LevelRows.residual).")
      .def(
          "level_rank",
          [](const ProblemCore& c, std::size_t k, double tolerance) {
            if (k >= c.view.levels.size())
              refuse("level_rank", "no level " + std::to_string(k + 1));
            RowsRank r;
            if (!unit_rows_rank(c.view.levels[k], tolerance, r))
              throw nb::value_error("singular_values: the Jacobi sweeps did not converge");
            return std::make_tuple(r.rank, r.rows, r.smallest_singular_value);
          },
          nb::arg("level"), nb::arg("tolerance"),
          "(rank, rows, smallest singular value) of level `level`'s (0: the first) equality rows "
          "that are not zero, each scaled to unit norm (wbc.control.controller.level_rank).");
  m.def(
      "unit_rows_rank",
      [](In A, double tolerance) {
        if (A.ndim() != 2) throw nb::value_error("unit_rows_rank: A must be 2-D (m, n)");
        LevelRowsView rows;
        rows.A = A.data();
        rows.m_eq = static_cast<Eigen::Index>(A.shape(0));
        rows.n = static_cast<Eigen::Index>(A.shape(1));
        RowsRank r;
        if (!unit_rows_rank(rows, tolerance, r))
          throw nb::value_error("singular_values: the Jacobi sweeps did not converge");
        return std::make_tuple(r.rank, r.rows, r.smallest_singular_value);
      },
      nb::arg("A"), nb::arg("tolerance"),
      "(rank, rows, smallest singular value) of the rows of A (m, n) that are not zero, each "
      "scaled to unit norm: the singular values above tolerance (wbc.control.controller.level_rank).");
}

}  // namespace

WBC_CORE_PART(problem, bind_problem);

}  // namespace wbc
