// The sliding-mode force tasks' rows (force_tasks.hpp) as classes of wbc._core: each is made
// once by its Python task (wbc.control.tasks.force_equality, wbc.control.tasks.force_limit), whose state
// attributes are NumPy views of the arrays here, and writes into the stack's buffers every tick.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/vector.h>

#include <string>
#include <vector>

#include "bindings.hpp"
#include "force_tasks.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using Vec = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Mat = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Block = nb::ndarray<double, nb::ndim<2>, nb::device::cpu>;  // a column slice: any strides
using View = nb::ndarray<nb::numpy, double, nb::ndim<1>>;
using Flags = nb::ndarray<nb::numpy, bool, nb::ndim<1>>;

constexpr std::size_t WRENCH = 6;  // [F; tau] in the tool frame

void fail(const std::string& where, const std::string& what) {
  throw nb::value_error((where + ": " + what).c_str());
}

// The inputs every compute reads, checked: wrench (6,), jacobian (6, nv), A (n, nv), b (n,).
RowBlock checked(const SlidingWrench& t, const char* where, const Vec& wrench, const Mat& jacobian,
                 Block& A, const Out& b, const char* b_name) {
  need(where, "wrench", wrench, WRENCH);
  need(where, "jacobian", jacobian, WRENCH, t.nv);
  need(where, "A", A, t.size(), t.nv);
  need(where, b_name, b, t.size());
  return RowBlock{A.data(), static_cast<std::ptrdiff_t>(A.stride(0)),
                  static_cast<std::ptrdiff_t>(A.stride(1))};
}

std::vector<int> checked_axes(const char* where, const std::vector<int>& axes) {
  if (axes.empty()) fail(where, "axes must not be empty");
  for (int a : axes)
    if (a < 0 || a >= static_cast<int>(WRENCH))
      fail(where, "axes must be wrench indices 0..5, got " + std::to_string(a));
  return axes;
}

View view(std::vector<double>& values) { return View(values.data(), {values.size()}); }

void bind_force_tasks(nb::module_& m) {
  const auto ref = nb::rv_policy::reference_internal;  // the view keeps the task alive
  nb::class_<SlidingWrench>(m, "SlidingWrenchCore",
                            "State of a sliding-mode task on the measured wrench "
                            "(wbc.control.tasks.force_equality.SlidingWrenchTask; src/force_tasks.hpp).")
      .def_prop_ro(
          "gains", [](SlidingWrench& t) { return view(t.gains); }, ref,
          "W_i [-] per axis (a writable view)")
      .def_prop_ro(
          "phi", [](SlidingWrench& t) { return view(t.phi); }, ref,
          "phi_i(k) = sigma_i + K sigma_i' [N or N m] (eq. 18-19)")
      .def_prop_ro(
          "phi_prev", [](SlidingWrench& t) { return view(t.phi_prev); }, ref, "phi_i(k-1)")
      .def_prop_ro(
          "error", [](SlidingWrench& t) { return view(t.error); }, ref,
          "sigma_i(k) [N or N m]")
      .def("reset", &SlidingWrench::reset, "phi and the derivative memory cleared.");

  nb::class_<ForceEquality, SlidingWrench>(
      m, "ForceEqualityCore",
      "The force_equality task's rows (wbc.control.tasks.force_equality.ForceEquality; "
      "Solanes 2018 eq. 18, 27-30, 34).")
      .def(
          "__init__",
          [](ForceEquality* self, const std::vector<int>& axes, double dt, std::size_t nv,
             const std::vector<double>& reference) {
            const char* where = "ForceEqualityCore";
            const std::vector<int> rows = checked_axes(where, axes);
            if (reference.size() != rows.size())
              fail(where, "reference must have " + std::to_string(rows.size()) + " values, got " +
                              std::to_string(reference.size()));
            new (self) ForceEquality(rows, dt, nv, reference);
          },
          nb::arg("axes"), nb::arg("dt"), nb::arg("nv"), nb::arg("reference"),
          "Wrench indices of the rows (x y z alpha beta gamma = 0..5), control period dt [s], "
          "joint count, F_i,ref [N or N m].")
      .def_prop_ro(
          "reference", [](ForceEquality& t) { return view(t.reference); }, ref,
          "F_i,ref [N or N m] (a writable view)")
      .def(
          "compute",
          [](ForceEquality& t, Vec wrench, Mat jacobian, Block A, Out b, double k,
             double switching_gain, double stiffness_sign) {
            const char* where = "ForceEqualityCore.compute";
            const RowBlock rows = checked(t, where, wrench, jacobian, A, b, "b");
            t.compute(wrench.data(), jacobian.data(), rows, b.data(), k, switching_gain,
                      stiffness_sign);
          },
          nb::arg("wrench"), nb::arg("jacobian"), nb::arg("A").noconvert(),
          nb::arg("b").noconvert(), nb::arg("k"), nb::arg("switching_gain"),
          nb::arg("stiffness_sign"),
          "Write A[:, qdd] = K_eq J_n rows and b = -s W sign(phi) u+ [m/s^2] in place, from "
          "the wrench in the tool frame (6,) and J_n (6, nv); K_eq = k [s], u+ [m/s^2].");

  nb::class_<ForceLimit, SlidingWrench>(
      m, "ForceLimitCore",
      "The force_limit task's rows (wbc.control.tasks.force_limit.ForceLimit; Solanes 2018 eq. 19, "
      "31-34, or the QP barrier).")
      .def(
          "__init__",
          [](ForceLimit* self, const std::vector<int>& axes, double dt, std::size_t nv) {
            new (self) ForceLimit(checked_axes("ForceLimitCore", axes), dt, nv);
          },
          nb::arg("axes"), nb::arg("dt"), nb::arg("nv"),
          "Wrench indices of the rows (0..5), control period dt [s], joint count.")
      .def_prop_ro(
          "active",
          [](ForceLimit& t) { return Flags(t.active.get(), {t.size()}); }, ref,
          "phi_i > 0 per axis")
      .def("reset", &ForceLimit::reset, "phi, the derivative memory and the active rows cleared.")
      .def(
          "compute_smc",
          [](ForceLimit& t, Vec wrench, Mat jacobian, Block A, Out b, double k,
             double switching_gain, double stiffness_sign, double f_max) {
            const char* where = "ForceLimitCore.compute_smc";
            const RowBlock rows = checked(t, where, wrench, jacobian, A, b, "b");
            t.compute_smc(wrench.data(), jacobian.data(), rows, b.data(), k, switching_gain,
                          stiffness_sign, f_max);
          },
          nb::arg("wrench"), nb::arg("jacobian"), nb::arg("A").noconvert(),
          nb::arg("b").noconvert(), nb::arg("k"), nb::arg("switching_gain"),
          nb::arg("stiffness_sign"), nb::arg("f_max"),
          "The paper's rows in place: K_in sign(F) J_n and -s W u+ [m/s^2] while phi > 0, "
          "zero rows otherwise; F_max [N].")
      .def(
          "compute_qp",
          [](ForceLimit& t, Vec wrench, Mat jacobian, Vec drift, Block A, Out upper, double k,
             double f_max, double stiffness_estimate, double barrier_rate,
             double recovery_rate) {
            const char* where = "ForceLimitCore.compute_qp";
            const RowBlock rows = checked(t, where, wrench, jacobian, A, upper, "upper");
            need(where, "drift", drift, WRENCH);
            t.compute_qp(wrench.data(), jacobian.data(), drift.data(), rows, upper.data(), k,
                         f_max, stiffness_estimate, barrier_rate, recovery_rate);
          },
          nb::arg("wrench"), nb::arg("jacobian"), nb::arg("drift"), nb::arg("A").noconvert(),
          nb::arg("upper").noconvert(), nb::arg("k"), nb::arg("f_max"),
          nb::arg("stiffness_estimate"), nb::arg("barrier_rate"), nb::arg("recovery_rate"),
          "The barrier rows in place: A[:, qdd] = -sign(F) J_n and their upper bound [m/s^2], "
          "with the drift dJ_n qd (6,), K_s [N/m] and gamma [1/s] inside and beyond the limit.");
}

}  // namespace

WBC_CORE_PART(force_tasks, bind_force_tasks);

}  // namespace wbc
