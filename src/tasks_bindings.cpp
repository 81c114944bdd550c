// The rows of the built-in tasks that are compiled (wbc.control.tasks), as classes of wbc._core: each
// is configured once by its Python task and writes into the stack's buffers (NumPy views) every
// tick.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <string>
#include <vector>

#include "bindings.hpp"
#include "joint_limits.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

void bind_tasks(nb::module_& m) {
  nb::class_<JointLimits>(m, "JointLimitsCore",
                          "The joint_limits task's bounds (wbc.control.tasks.limits.JointLimits; "
                          "src/joint_limits.hpp).")
      .def(
          "__init__",
          [](JointLimits* self, In q_min, In q_max, In v_max, In a_max, In brake, double T,
             double dt, bool position, bool velocity, bool acceleration) {
            const std::size_t n = q_min.size();
            const char* where = "JointLimitsCore";
            need_size(where, "q_max", q_max.size(), n);
            need_size(where, "v_max", v_max.size(), n);
            need_size(where, "a_max", a_max.size(), n);
            need_size(where, "brake", brake.size(), n);
            new (self) JointLimits{position,       velocity,       acceleration,
                                   T,              dt,             values(q_min),
                                   values(q_max),  values(v_max),  values(a_max),
                                   values(brake)};
          },
          nb::arg("q_min"), nb::arg("q_max"), nb::arg("v_max"), nb::arg("a_max"),
          nb::arg("brake"), nb::arg("T"), nb::arg("dt"), nb::arg("position"),
          nb::arg("velocity"), nb::arg("acceleration"),
          "Limits [rad, rad/s, rad/s^2], brake = 2 b qdd_max [rad/s^2], look-ahead T [s], "
          "control period dt [s], and which limits are expressed.")
      .def(
          "bounds",
          [](const JointLimits& jl, In q, In v, Out lower, Out upper, Out error) {
            const std::size_t n = jl.q_min.size();
            const char* where = "JointLimitsCore.bounds";
            need_size(where, "q", q.size(), n);
            need_size(where, "v", v.size(), n);
            need_size(where, "lower", lower.size(), n);
            need_size(where, "upper", upper.size(), n);
            need_size(where, "error", error.size(), n);
            jl.bounds(q.data(), v.data(), lower.data(), upper.data(), error.data());
          },
          nb::arg("q"), nb::arg("v"), nb::arg("lower").noconvert(), nb::arg("upper").noconvert(),
          nb::arg("error").noconvert(),
          "Write the bounds on qdd [rad/s^2] at q [rad], v [rad/s] and the distance to the "
          "nearest position limit [rad] into lower, upper, error (in place).");
}

}  // namespace

WBC_CORE_PART(tasks, bind_tasks);

}  // namespace wbc
