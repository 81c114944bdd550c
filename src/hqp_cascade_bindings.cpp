// The hqp cascade (src/hqp_cascade.hpp) as wbc._core.HqpCascadeCore, the engine of
// wbc.solvers.hqp.HqpSolver (backend proxsuite): one call per tick.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/string.h>

#include <string>
#include <vector>

#include "bindings.hpp"
#include "hqp_cascade.hpp"
#include "problem_core.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using Array = nb::ndarray<nb::numpy, double>;

// The cascade and the reports of its last solve.
struct HqpCascadeCore {
  explicit HqpCascadeCore(const HqpSettings& s) : cascade(s) {}
  HqpCascade cascade;
  std::vector<LevelReport> reports;
  Eigen::VectorXd x;

  const LevelReport& report(std::size_t k) const {
    if (k >= reports.size())
      throw nb::index_error(("HqpCascadeCore: the last solve reached " +
                             std::to_string(reports.size()) + " levels, not level " +
                             std::to_string(k + 1))
                                .c_str());
    return reports[k];
  }
};

void bind_hqp_cascade(nb::module_& m) {
  nb::class_<HqpCascadeCore>(m, "HqpCascadeCore",
                             "The hqp cascade over ProxSuite's dense QP, one call per tick "
                             "(wbc.solvers.hqp; src/hqp_cascade.hpp).")
      .def(
          "__init__",
          [](HqpCascadeCore* self, double eps_abs, int max_iter, double eps_dual_infeasibility,
             bool polish, double active_dual_tolerance, double relaxation, double rank_tolerance,
             bool relax_infeasible, bool fast_path, double regularization) {
            HqpSettings s;
            s.eps_abs = eps_abs;
            s.max_iter = max_iter;
            s.eps_dual_infeasibility = eps_dual_infeasibility;
            s.polish = polish;
            s.active_dual_tolerance = active_dual_tolerance;
            s.relaxation = relaxation;
            s.rank_tolerance = rank_tolerance;
            s.relax_infeasible = relax_infeasible;
            s.fast_path = fast_path;
            s.regularization = regularization;
            new (self) HqpCascadeCore(s);
          },
          nb::kw_only(), nb::arg("eps_abs"), nb::arg("max_iter"),
          nb::arg("eps_dual_infeasibility"), nb::arg("polish"), nb::arg("active_dual_tolerance"),
          nb::arg("relaxation"), nb::arg("rank_tolerance"), nb::arg("relax_infeasible"),
          nb::arg("fast_path"), nb::arg("regularization"),
          "The options of wbc.solvers.hqp.HqpOptions (relax_infeasible: on_infeasible relax).")
      .def("reset", [](HqpCascadeCore& c) { c.cascade.reset(); },
           "Drop every level's workspace: the next solve starts cold.")
      .def(
          "solve",
          [](HqpCascadeCore& c, const ProblemCore& problem) {
            const bool ok = c.cascade.solve(problem.view, c.x, c.reports);
            const std::size_t n = static_cast<std::size_t>(c.x.size()), L = c.reports.size();
            auto* out = new double[n + 1 + 2 * L];
            nb::capsule owner(out, [](void* p) noexcept { delete[] static_cast<double*>(p); });
            for (std::size_t i = 0; i < n; ++i) out[i] = c.x[static_cast<Eigen::Index>(i)];
            out[n] = ok ? 1.0 : 0.0;
            for (std::size_t k = 0; k < L; ++k) {
              out[n + 1 + 2 * k] = static_cast<double>(static_cast<int>(c.reports[k].outcome));
              out[n + 2 + 2 * k] = c.reports[k].iterations;
            }
            const std::size_t shape[1] = {n + 1 + 2 * L};
            return Array(out, 1, shape, owner);
          },
          nb::arg("problem"), nb::rv_policy::move,
          "Solve the tick's problem: one block [x (n), ok, then per level reached (outcome, "
          "ProxSuite iterations or -1)]; outcome 0 no freedom left, 1 fast path, 2 QP, 3 held "
          "(its QP failed although feasible), 4 relaxed, 5 failed (the solve stopped there).")
      .def(
          "status", [](const HqpCascadeCore& c, std::size_t k) { return c.report(k).status; },
          nb::arg("level"), "ProxSuite's status of level `level`'s QP in the last solve.")
      .def(
          "slack",
          [](const HqpCascadeCore& c, std::size_t k) {
            const Eigen::VectorXd& s = c.report(k).slack;
            auto* out = new double[s.size() ? s.size() : 1];
            nb::capsule owner(out, [](void* p) noexcept { delete[] static_cast<double*>(p); });
            for (Eigen::Index i = 0; i < s.size(); ++i) out[i] = s[i];
            const std::size_t shape[1] = {static_cast<std::size_t>(s.size())};
            return Array(out, 1, shape, owner);
          },
          nb::arg("level"), nb::rv_policy::move,
          "Each inequality row's violation at the least violation of a relaxed or failed level "
          "(the hard rows, those kept from above, then its own).");
}

}  // namespace

WBC_CORE_PART(hqp_cascade, bind_hqp_cascade);

}  // namespace wbc
