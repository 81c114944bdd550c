// The controller's snapshot (snapshot.hpp) as wbc._core.SnapshotCore, the engine of
// wbc.model.robot.RobotModel.snapshot.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <string>

#include "bindings.hpp"
#include "pinocchio_model.hpp"
#include "snapshot.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Array = nb::ndarray<nb::numpy, double>;

// The snapshot core and the Python model it reads.
struct PySnapshot {
  nb::object model_owner;
  SnapshotCore core;
  double last_pitch = 0.0;

  PySnapshot(nb::object model, std::size_t tool_frame)
      : model_owner(model), core(model_from_python(model.ptr()), tool_frame) {}
};

// The snapshot's arrays at (q, v) in one fresh block (one NumPy array: exporting an array costs
// about a microsecond, so the caller takes views of it): transform (4, 4), pose (6,),
// pose_rate (6,), acc_local (6,), drift_analytic (6,), J_local, J_world, J_analytic (6, nv),
// M (nv, nv), h (nv,), in this order, row-major. None at the angles' singularity (then
// last_pitch holds the pitch).
nb::object compute(PySnapshot& s, In q, In v, nb::object jacobian_error) {
  const std::size_t nv = static_cast<std::size_t>(s.core.nv());
  need_size("SnapshotCore.compute", "q", q.size(), static_cast<std::size_t>(s.core.nq()));
  need_size("SnapshotCore.compute", "v", v.size(), nv);
  const double* err = nullptr;
  In err_array;
  if (!jacobian_error.is_none()) {
    err_array = nb::cast<In>(jacobian_error);
    need_size("SnapshotCore.compute", "jacobian_error", err_array.size(), 6 * nv);
    err = err_array.data();
  }
  const std::size_t n = 16 + 6 * 4 + 3 * 6 * nv + nv * nv + nv;
  auto* block = new double[n];
  nb::capsule owner(block, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  double* at = block;
  auto take = [&at](std::size_t k) {
    double* p = at;
    at += k;
    return p;
  };
  SnapshotArrays out;
  out.transform = take(16);
  out.pose = take(6);
  out.pose_rate = take(6);
  out.acc_local = take(6);
  out.drift_analytic = take(6);
  out.J_local = take(6 * nv);
  out.J_world = take(6 * nv);
  out.J_analytic = take(6 * nv);
  out.M = take(nv * nv);
  out.h = take(nv);
  if (!s.core.compute(q.data(), v.data(), err, out, &s.last_pitch)) return nb::none();
  const std::size_t shape[1] = {n};
  return nb::cast(Array(block, 1, shape, owner), nb::rv_policy::move);
}

void bind_snapshot(nb::module_& m) {
  // the angles' thresholds, defined once in snapshot.hpp (wbc.model.rpy reads them from here)
  m.attr("PITCH_SINGULAR_COS") = kPitchSingularCos;
  m.attr("RATES_AMPLIFICATION_MAX") = kRatesAmplificationMax;
  m.attr("PITCH_STOP_COS") = kPitchStopCos;
  nb::class_<PySnapshot>(m, "SnapshotCore",
                         "The controller's per-tick kinematics and dynamics in one call (the "
                         "engine of wbc.model.robot.RobotModel.snapshot; see src/snapshot.hpp).")
      .def(nb::init<nb::object, std::size_t>(), nb::arg("model"), nb::arg("tool_frame"),
           "model: a pinocchio.Model; tool_frame: its frame index.")
      .def("compute", &compute, nb::arg("q"), nb::arg("v"),
           nb::arg("jacobian_error").none() = nb::none(),
           "The snapshot at q [rad], v [rad/s] as one block: transform (4, 4), pose (6,), "
           "pose_rate (6,), acc_local (6,), drift_analytic (6,), J_local, J_world, J_analytic "
           "(6, nv), M (nv, nv), h (nv,), row-major in this order; None at the singularity of "
           "the angles.")
      .def_prop_ro("last_pitch", [](const PySnapshot& s) { return s.last_pitch; },
                   "The pitch [rad] of the last compute (the singular one when it returned None).");
}

}  // namespace

WBC_CORE_PART(snapshot, bind_snapshot);

}  // namespace wbc
