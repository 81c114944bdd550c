// The references' time laws (references.hpp) in wbc._core: the functions, and the pose
// references as classes whose evaluate(t) returns one block (p, p', p'') of 18 values.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <algorithm>
#include <string>

#include "bindings.hpp"
#include "references.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Array = nb::ndarray<nb::numpy, double>;

void copy_into(const char* where, const char* name, const In& a, std::size_t n, double* out) {
  need_size(where, name, a.size(), n);
  std::copy(a.data(), a.data() + n, out);
}

// (p, p', p'') of a pose reference at t as one fresh block of 18 values.
template <typename Reference>
nb::object evaluate_block(const Reference& ref, double t) {
  auto* block = new double[18];
  nb::capsule owner(block, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  ref.evaluate(t, block, block + 6, block + 12);
  const std::size_t shape[1] = {18};
  return nb::cast(Array(block, 1, shape, owner), nb::rv_policy::move);
}

void bind_references(nb::module_& m) {
  m.def(
      "smoothstep_integral",
      [](double t, double duration) {
        double out[3];
        smoothstep_integral(t, duration, out);
        return nb::make_tuple(out[0], out[1], out[2]);
      },
      nb::arg("t"), nb::arg("duration"),
      "(integral of sigma [s], sigma [-], d sigma / dt [1/s]) of the ramp sigma = 3 x^2 - 2 x^3, "
      "x = t / duration.");
  m.def(
      "sigmoid_pulse",
      [](double t, double peak, double rate, double t_on, double t_off) {
        double out[4];
        sigmoid_pulse(t, peak, rate, t_on, t_off, out);
        return nb::make_tuple(out[0], out[1], out[2], out[3]);
      },
      nb::arg("t"), nb::arg("peak"), nb::arg("rate"), nb::arg("t_on"), nb::arg("t_off"),
      "(y, y', y'', integral of y from 0 to t) of Gierlak's two-sigmoid pulse (A18), (A27).");

  nb::class_<Circle>(m, "CircleCore", "wbc.control.references.Circle's time law.")
      .def(
          "__init__",
          [](Circle* self, In center, double radius, double omega, In rpy, double start_time,
             double ramp_time, double start_angle) {
            Circle c{};
            copy_into("CircleCore", "center", center, 3, c.center);
            copy_into("CircleCore", "rpy", rpy, 3, c.rpy);
            c.radius = radius;
            c.omega = omega;
            c.start_time = start_time;
            c.ramp_time = ramp_time;
            c.start_angle = start_angle;
            new (self) Circle(c);
          },
          nb::arg("center"), nb::arg("radius"), nb::arg("omega"), nb::arg("rpy"),
          nb::arg("start_time"), nb::arg("ramp_time"), nb::arg("start_angle"),
          "center [m], radius [m], omega [rad/s] (signed), rpy [rad], start and ramp times [s], "
          "start angle [rad].")
      .def("evaluate", &evaluate_block<Circle>, nb::arg("t"),
           "(p, p', p'') at t [s] as one block of 18 values.");

  nb::class_<SigmoidCircle>(m, "SigmoidCircleCore", "wbc.control.references.SigmoidCircle's time law.")
      .def(
          "__init__",
          [](SigmoidCircle* self, In center, double radius, double height, double start_angle,
             double max_speed, double rate, double start_time, double stop_time,
             double direction, In rpy) {
            SigmoidCircle c{};
            copy_into("SigmoidCircleCore", "center", center, 2, c.center);
            copy_into("SigmoidCircleCore", "rpy", rpy, 3, c.rpy);
            c.radius = radius;
            c.height = height;
            c.start_angle = start_angle;
            c.max_speed = max_speed;
            c.rate = rate;
            c.start_time = start_time;
            c.stop_time = stop_time;
            c.direction = direction;
            new (self) SigmoidCircle(c);
          },
          nb::arg("center"), nb::arg("radius"), nb::arg("height"), nb::arg("start_angle"),
          nb::arg("max_speed"), nb::arg("rate"), nb::arg("start_time"), nb::arg("stop_time"),
          nb::arg("direction"), nb::arg("rpy"),
          "Gierlak (A20)-(A27): center (x_O, y_O) [m], R [m], w [m], phi_0 [rad], c'_dmax "
          "[m/s], w_tau [1/s], t_tau_s, t_tau_k [s], direction (+1 or -1), rpy [rad].")
      .def("evaluate", &evaluate_block<SigmoidCircle>, nb::arg("t"),
           "(p, p', p'') at t [s] as one block of 18 values.");
}

}  // namespace

WBC_CORE_PART(references, bind_references);

}  // namespace wbc
