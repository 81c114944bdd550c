// The rows of pose_tracking and posture (pose_tracking.hpp) as wbc._core.PoseTrackingCore and
// wbc._core.PostureCore: each is configured once by its Python task and writes into the stack's
// buffers (NumPy views) every tick.
//
// The snapshot's and the reference's arrays are read as float64 C-contiguous (another dtype or
// layout is converted, as NumPy would); the rows A are the stack's column block of the joint
// accelerations, a strided view written in place; b and the errors are float64 C-contiguous
// arrays written in place. A wrong shape raises ValueError naming the call and the argument.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/vector.h>

#include <cstddef>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "pose_tracking.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Matrix = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using OutRows = nb::ndarray<double, nb::ndim<2>, nb::device::cpu>;

constexpr std::size_t kPoseSize = 6;  // x y z roll pitch yaw

[[noreturn]] void refuse(const char* where, const char* name, const std::string& cause) {
  throw nb::value_error((std::string(where) + ": " + name + " " + cause).c_str());
}

void pose_rows(const PoseTracking& task, In pose_ref, In pose_rate_ref, In pose_acc_ref,
               In pose_tool, In pose_rate_tool, In drift_analytic, Matrix jacobian_analytic,
               double kp, double kv, double switching_gain, bool drift_compensation, OutRows A,
               Out b, Out error, Out error_rate) {
  const char* where = "PoseTrackingCore.rows";
  const std::size_t m = task.axes.size();
  need(where, "pose_ref", pose_ref, kPoseSize);
  need(where, "pose_rate_ref", pose_rate_ref, kPoseSize);
  need(where, "pose_acc_ref", pose_acc_ref, kPoseSize);
  need(where, "pose_tool", pose_tool, kPoseSize);
  need(where, "pose_rate_tool", pose_rate_tool, kPoseSize);
  need(where, "drift_analytic", drift_analytic, kPoseSize);
  const std::size_t nv = jacobian_analytic.shape(1);
  need(where, "jacobian_analytic", jacobian_analytic, kPoseSize, nv);
  need(where, "A", A, m, nv);
  need(where, "b", b, m);
  need(where, "error", error, m);
  need(where, "error_rate", error_rate, m);
  const PoseTrackingGains gains{kp, kv, switching_gain, drift_compensation};
  task.rows(pose_ref.data(), pose_rate_ref.data(), pose_acc_ref.data(), pose_tool.data(),
            pose_rate_tool.data(), drift_analytic.data(), jacobian_analytic.data(), nv, gains,
            StridedRows{A.data(), A.stride(0), A.stride(1)}, b.data(), error.data(),
            error_rate.data());
}

void bind_pose_tasks(nb::module_& m) {
  nb::class_<PoseTracking>(m, "PoseTrackingCore",
                           "The rows of the pose_tracking task, Solanes eq. (37) "
                           "(wbc.control.tasks.pose_tracking.PoseTracking; src/pose_tracking.hpp).")
      .def(
          "__init__",
          [](PoseTracking* self, std::vector<std::size_t> axes) {
            for (std::size_t k : axes)
              if (k >= kPoseSize)
                refuse("PoseTrackingCore", "axes",
                       "must be rows of the pose 0..5 (x y z roll pitch yaw), got " +
                           std::to_string(k));
            new (self) PoseTracking{std::move(axes)};
          },
          nb::arg("axes"),
          "The tracked rows of the pose [x, y, z, roll, pitch, yaw], as indices 0..5.")
      .def_prop_ro(
          "axes", [](const PoseTracking& task) { return task.axes; },
          "The tracked rows of the pose, as indices 0..5.")
      .def("rows", &pose_rows, nb::arg("pose_ref"), nb::arg("pose_rate_ref"),
           nb::arg("pose_acc_ref"), nb::arg("pose_tool"), nb::arg("pose_rate_tool"),
           nb::arg("drift_analytic"), nb::arg("jacobian_analytic"), nb::arg("kp"), nb::arg("kv"),
           nb::arg("switching_gain"), nb::arg("drift_compensation"), nb::arg("A").noconvert(),
           nb::arg("b").noconvert(), nb::arg("error").noconvert(),
           nb::arg("error_rate").noconvert(),
           "Eq. (37): write the rows A (the columns of qdd) = J on the axes, b [m/s^2, rad/s^2], "
           "the error e = p_ref - p [m, rad] (angles wrapped into [-pi, pi)) and its rate "
           "[m/s, rad/s] in place, from the reference p, p', p'', the tool's pose and rate, the "
           "drift J' q' and the analytic Jacobian J (6, nv), with the gains kp = K_Tp [1/s^2], "
           "kv = K_Tv [1/s] and switching_gain = u_T+ (0: no switching term).");

  nb::class_<Posture>(m, "PostureCore",
                      "The rows of the posture task, Solanes eq. (38) "
                      "(wbc.control.tasks.posture.Posture; src/pose_tracking.hpp).")
      .def(
          "__init__",
          [](Posture* self, In q0) {
            new (self) Posture{std::vector<double>(q0.data(), q0.data() + q0.shape(0))};
          },
          nb::arg("q0"), "The target configuration q0 [rad] of a model of revolute and "
                         "prismatic joints (nq = nv).")
      .def(
          "compute",
          [](const Posture& task, In q, In v, double kp, double kv, Out b, Out error) {
            const char* where = "PostureCore.compute";
            const std::size_t n = task.q0.size();
            need(where, "q", q, n);
            need(where, "v", v, n);
            need(where, "b", b, n);
            need(where, "error", error, n);
            task.error(q.data(), error.data());
            Posture::rows(n, error.data(), v.data(), kp, kv, b.data());
          },
          nb::arg("q"), nb::arg("v"), nb::arg("kp"), nb::arg("kv"), nb::arg("b").noconvert(),
          nb::arg("error").noconvert(),
          "Eq. (38) for revolute and prismatic joints: write error = q0 - q [rad] and b = kp "
          "error - kv v [rad/s^2] in place, at q [rad], v [rad/s], kp = K_3p [1/s^2], "
          "kv = K_3v [1/s].")
      .def_static(
          "rows",
          [](In error, In v, double kp, double kv, Out b) {
            const char* where = "PostureCore.rows";
            const std::size_t n = error.shape(0);
            need(where, "v", v, n);
            need(where, "b", b, n);
            Posture::rows(n, error.data(), v.data(), kp, kv, b.data());
          },
          nb::arg("error"), nb::arg("v"), nb::arg("kp"), nb::arg("kv"), nb::arg("b").noconvert(),
          "Eq. (38) from a configuration error [rad] computed on the manifold (pin.difference): "
          "write b = kp error - kv v [rad/s^2] in place.");
}

}  // namespace

WBC_CORE_PART(pose_tasks, bind_pose_tasks);

}  // namespace wbc
