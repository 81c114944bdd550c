// The switching-gain laws (switching_gains.hpp) in wbc._core: each call updates the gains and the
// run counters in place (NumPy views: the gains are the force tasks' compiled arrays).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstdint>
#include <string>

#include "bindings.hpp"
#include "switching_gains.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Count = nb::ndarray<std::int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

void bind_switching_gains(nb::module_& m) {
  m.def(
      "equality_switching_step",
      [](In phi, In phi_prev, Out gains, Count same_run, int relaxation, double step) {
        const char* where = "equality_switching_step";
        const std::size_t n = gains.size();
        need_size(where, "phi", phi.size(), n);
        need_size(where, "phi_prev", phi_prev.size(), n);
        need_size(where, "same_run", same_run.size(), n);
        equality_switching_step(phi.data(), phi_prev.data(), gains.data(), same_run.data(), n,
                                relaxation, step);
      },
      nb::arg("phi"), nb::arg("phi_prev"), nb::arg("gains").noconvert(),
      nb::arg("same_run").noconvert(), nb::arg("relaxation"), nb::arg("step"),
      "Solanes eq. (21) on the equality rows, in place (gains, same_run).");
  m.def(
      "inequality_switching_step",
      [](In phi, In phi_prev, Out gains, Count violated_run, int relaxation, double step,
         bool adapt) {
        const char* where = "inequality_switching_step";
        const std::size_t n = gains.size();
        need_size(where, "phi", phi.size(), n);
        need_size(where, "phi_prev", phi_prev.size(), n);
        need_size(where, "violated_run", violated_run.size(), n);
        inequality_switching_step(phi.data(), phi_prev.data(), gains.data(),
                                  violated_run.data(), n, relaxation, step, adapt);
      },
      nb::arg("phi"), nb::arg("phi_prev"), nb::arg("gains").noconvert(),
      nb::arg("violated_run").noconvert(), nb::arg("relaxation"), nb::arg("step"),
      nb::arg("adapt"),
      "Solanes eq. (22) on the inequality rows, in place (violated_run always, the gains when "
      "adapt).");
}

}  // namespace

WBC_CORE_PART(switching_gains, bind_switching_gains);

}  // namespace wbc
