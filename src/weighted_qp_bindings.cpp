// The weighted solver's QP (src/weighted_qp.hpp) as wbc._core.WeightedCore, the engine of
// wbc.solvers.weighted.WeightedSolver with its compiled backend: one call per tick.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>

#include "bindings.hpp"
#include "problem_core.hpp"
#include "weighted_qp.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using Array = nb::ndarray<nb::numpy, double>;

void bind_weighted(nb::module_& m) {
  nb::class_<WeightedQP>(m, "WeightedCore",
                         "Every level in one weighted QP over ProxSuite's dense QP, polished on "
                         "its active set (wbc.solvers.weighted; src/weighted_qp.hpp).")
      .def(
          "__init__",
          [](WeightedQP* self, double eps_abs, int max_iter, double eps_dual_infeasibility,
             bool polish, double active_dual_tolerance, double regularization) {
            WeightedSettings s;
            s.eps_abs = eps_abs;
            s.max_iter = max_iter;
            s.eps_dual_infeasibility = eps_dual_infeasibility;
            s.polish = polish;
            s.active_dual_tolerance = active_dual_tolerance;
            s.regularization = regularization;
            new (self) WeightedQP(s);
          },
          nb::kw_only(), nb::arg("eps_abs"), nb::arg("max_iter"),
          nb::arg("eps_dual_infeasibility"), nb::arg("polish"), nb::arg("active_dual_tolerance"),
          nb::arg("regularization"), "The options of wbc.solvers.weighted.WeightedOptions.")
      .def("reset", &WeightedQP::reset, "Drop the workspace: the next solve starts cold.")
      .def(
          "solve",
          [](WeightedQP& w, const ProblemCore& problem) {
            Eigen::VectorXd x;
            const bool ok = w.solve(problem.view, x);
            const std::size_t n = static_cast<std::size_t>(x.size());
            auto* out = new double[n + 2];
            nb::capsule owner(out, [](void* p) noexcept { delete[] static_cast<double*>(p); });
            for (std::size_t i = 0; i < n; ++i) out[i] = x[static_cast<Eigen::Index>(i)];
            out[n] = ok ? 1.0 : 0.0;
            out[n + 1] = w.iterations;
            const std::size_t shape[1] = {n + 2};
            return Array(out, 1, shape, owner);
          },
          nb::arg("problem"), nb::rv_policy::move,
          "Solve the tick's problem: one block [x (n), ok, ProxSuite's iterations].")
      .def_ro("status", &WeightedQP::status, "ProxSuite's status of the last solve.");
}

}  // namespace

WBC_CORE_PART(weighted, bind_weighted);

}  // namespace wbc
