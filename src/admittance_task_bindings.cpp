// The rows of the admittance task (admittance_task.hpp) as wbc._core.AdmittanceCore: configured
// once with the gains by its Python task (wbc.control.tasks.admittance.Admittance), it writes into the
// stack's buffers (NumPy views) every tick.
//
// The snapshot's and the reference's arrays are read as float64 C-contiguous (another dtype or
// layout is converted, as NumPy would); the rows A are the stack's column block of the joint
// accelerations, a strided view written in place; b and the error are float64 C-contiguous
// arrays written in place. A wrong shape raises ValueError naming the call and the argument.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <string>

#include "admittance_task.hpp"
#include "bindings.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Matrix = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using OutRows = nb::ndarray<double, nb::ndim<2>, nb::device::cpu>;

constexpr std::size_t kPoseSize = 6;  // x y z roll pitch yaw; also a wrench [F; tau]

void copy_gains(const char* name, const In& values, double out[kPoseSize]) {
  need_size("AdmittanceCore", name, values.shape(0), kPoseSize);
  for (std::size_t k = 0; k < kPoseSize; ++k) {
    if (!(values(k) >= 0.0))  // NaN too
      throw nb::value_error(("AdmittanceCore: " + std::string(name) +
                             " must be >= 0 on every row, got " + std::to_string(values(k)) +
                             " in row " + std::to_string(k))
                                .c_str());
    out[k] = values(k);
  }
}

void admittance_rows(const Admittance& task, In pose_ref, In pose_rate_ref, In pose_acc_ref,
                     Matrix transform_tool_to_world, In pose_tool, In pose_rate_tool,
                     In wrench_in_tool, In drift_tool_local, Matrix jacobian_tool_local, In v,
                     double force_z, bool use_lateral_forces, OutRows A, Out b, Out error) {
  const char* where = "AdmittanceCore.rows";
  need_size(where, "pose_ref", pose_ref.shape(0), kPoseSize);
  need_size(where, "pose_rate_ref", pose_rate_ref.shape(0), kPoseSize);
  need_size(where, "pose_acc_ref", pose_acc_ref.shape(0), kPoseSize);
  need(where, "transform_tool_to_world", transform_tool_to_world, 4, 4);
  need_size(where, "pose_tool", pose_tool.shape(0), kPoseSize);
  need_size(where, "pose_rate_tool", pose_rate_tool.shape(0), kPoseSize);
  need_size(where, "wrench_in_tool", wrench_in_tool.shape(0), kPoseSize);
  need_size(where, "drift_tool_local", drift_tool_local.shape(0), kPoseSize);
  const std::size_t nv = jacobian_tool_local.shape(1);
  need(where, "jacobian_tool_local", jacobian_tool_local, kPoseSize, nv);
  need_size(where, "v", v.shape(0), nv);
  need(where, "A", A, kPoseSize, nv);
  need_size(where, "b", b.shape(0), kPoseSize);
  need_size(where, "error", error.shape(0), kPoseSize);
  task.rows(pose_ref.data(), pose_rate_ref.data(), pose_acc_ref.data(),
            transform_tool_to_world.data(), pose_tool.data(), pose_rate_tool.data(),
            wrench_in_tool.data(), drift_tool_local.data(), jacobian_tool_local.data(), v.data(),
            nv, force_z, use_lateral_forces, StridedRows{A.data(), A.stride(0), A.stride(1)},
            b.data(), error.data());
}

void bind_admittance_task(nb::module_& m) {
  nb::class_<Admittance>(m, "AdmittanceCore",
                         "The rows of the admittance task, Solanes eq. (39)-(44) "
                         "(wbc.control.tasks.admittance.Admittance; src/admittance_task.hpp).")
      .def(
          "__init__",
          [](Admittance* self, In mass, In damping, In stiffness) {
            AdmittanceGains gains{};
            copy_gains("mass", mass, gains.mass);
            copy_gains("damping", damping, gains.damping);
            copy_gains("stiffness", stiffness, gains.stiffness);
            new (self) Admittance{gains};
          },
          nb::arg("mass"), nb::arg("damping"), nb::arg("stiffness"),
          "The diagonal gains of eq. (39)-(40), 6 values each, >= 0: mass = M_d [kg, kg m^2], "
          "damping = C_d [N s/m, N m s/rad], stiffness = K_d [N/m, N m/rad].")
      .def("rows", &admittance_rows, nb::arg("pose_ref"), nb::arg("pose_rate_ref"),
           nb::arg("pose_acc_ref"), nb::arg("transform_tool_to_world"), nb::arg("pose_tool"),
           nb::arg("pose_rate_tool"), nb::arg("wrench_in_tool"), nb::arg("drift_tool_local"),
           nb::arg("jacobian_tool_local"), nb::arg("v"), nb::arg("force_z"),
           nb::arg("use_lateral_forces"), nb::arg("A").noconvert(), nb::arg("b").noconvert(),
           nb::arg("error").noconvert(),
           "Eq. (44): write the rows A (the columns of qdd) = M_d J_n, b [N, N m] and the error "
           "e_n = (LR)^-1 (p_ref - p) [m, rad] (angles wrapped into [-pi, pi)) in place, from the "
           "reference p, p', p'' (world, Solanes' angles), the snapshot's transform (4, 4), "
           "pose and its rate, wrench in the tool frame, classical drift and Jacobian J_n (6, nv) "
           "in the tool frame, the joint velocity v [rad/s], force_z = F_z,ref [N] and "
           "use_lateral_forces (False: F_x, F_y are left out of Delta F).");
}

}  // namespace

WBC_CORE_PART(admittance_task, bind_admittance_task);

}  // namespace wbc
