// The compiled plant (plant.hpp) as wbc._core.PlantCore, the engine of wbc.sim.plant.Plant.
//
// Arrays are taken as C-contiguous float64 views (bool for the implicit-friction mask) and
// checked for their shapes; the state is returned as fresh NumPy copies.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/function.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <cmath>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "bindings.hpp"
#include "pinocchio_model.hpp"
#include "plant.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using InBool = nb::ndarray<const bool, nb::c_contig, nb::device::cpu>;
using Array = nb::ndarray<nb::numpy, double>;
using BoolArray = nb::ndarray<nb::numpy, bool>;
// A schedule as (times (n,), values (n, dim), slopes (n - 1, dim)), those of
// wbc.sim.schedule.Schedule.
using ScheduleArgs = std::tuple<In, In, In>;

// A NumPy array owning a copy of the values at `data`, shaped `shape`.
nb::object copy_array(const double* data, std::initializer_list<std::size_t> shape) {
  std::size_t n = 1;
  for (std::size_t e : shape) n *= e;
  auto* buf = new double[n];
  std::copy(data, data + n, buf);
  nb::capsule owner(buf, [](void* p) noexcept { delete[] static_cast<double*>(p); });
  return nb::cast(Array(buf, shape.size(), shape.begin(), owner), nb::rv_policy::move);
}

Schedule schedule(const char* where, const ScheduleArgs& args) {
  const auto& [times, vals, slopes] = args;
  Schedule s;
  s.times = values(times);
  s.values = values(vals);
  s.slopes = values(slopes);
  s.dim = times.size() ? vals.size() / times.size() : 0;
  if (s.times.empty() || s.values.size() != s.times.size() * s.dim ||
      s.slopes.size() != (s.times.size() - 1) * s.dim)
    throw nb::value_error((std::string(where) + ": a schedule is (times (n,), values (n, dim), "
                                                "slopes (n - 1, dim))")
                              .c_str());
  return s;
}

// The plant, and the Python objects it relies on (the model; the last result of a Python
// contact model).
struct PyPlant {
  nb::object model_owner;
  PlantCore core;
  nb::object last_contact = nb::none();

  PyPlant(nb::object model, std::size_t tool_frame, double dt)
      : model_owner(model), core(model_from_python(model.ptr()), tool_frame, dt) {}

  std::size_t nv() const { return static_cast<std::size_t>(core.nv()); }
  std::size_t nq() const { return static_cast<std::size_t>(core.nq()); }
};

// A scene and the state of its last evaluation.
struct PyScene {
  ContactScene scene;
  ContactState state;
};

// Build a ContactScene object from its arguments (ContactScene.__init__).
void init_scene(PyScene* self, In points, In weights, std::size_t n_face, In ball_center,
                 double ball_radius, double side_reach, double k_base,
                 std::optional<ScheduleArgs> k_schedule, double k_sheet, double damping, double mu,
                 double v_eps, In defects, In regions, In obstacles,
                 std::vector<std::tuple<std::size_t, double, double, std::optional<ScheduleArgs>>>
                     timed,
                 const SurfaceMotion& surface) {
  const char* where = "ContactScene";
  ContactScene s;
  s.points = values(points);
  s.weights = values(weights);
  s.n_face = n_face;
  need_size(where, "ball_center", ball_center.size(), 3);
  std::copy(ball_center.data(), ball_center.data() + 3, s.ball_center);
  s.ball_radius = ball_radius;
  s.side_reach = side_reach;
  s.k_base = k_base;
  if (k_schedule) s.k_schedule = schedule(where, *k_schedule);
  s.k_sheet = k_sheet;
  s.damping = damping;
  s.mu = mu;
  s.v_eps = v_eps;
  s.defects = values(defects);
  s.regions = values(regions);
  s.obstacles = values(obstacles);
  need_size(where, "defects", s.defects.size() % 9, 0);
  need_size(where, "regions", s.regions.size() % 5, 0);
  need_size(where, "obstacles", s.obstacles.size() % 13, 0);
  for (const auto& [row, appear, disappear, center] : timed) {
    if (row >= s.obstacles.size() / 13) throw nb::value_error("ContactScene: a timed row is not an obstacle");
    TimedObstacle ob;
    ob.row = row;
    ob.appear_at = appear;
    ob.disappear_at = disappear;
    if (center) ob.center = schedule(where, *center);
    s.timed.push_back(std::move(ob));
  }
  s.surface = surface;
  ContactState state;
  size_state(s, state);  // checks the shapes, before the object exists
  new (self) PyScene{std::move(s), std::move(state)};
}

SurfaceMotion make_motion(In rpy, In position, In R_static, std::optional<ScheduleArgs> tilt,
                          std::optional<ScheduleArgs> translation) {
  const char* where = "SurfaceMotion";
  SurfaceMotion m;
  need_size(where, "rpy", rpy.size(), 3);
  need_size(where, "position", position.size(), 3);
  need_size(where, "R_static", R_static.size(), 9);
  std::copy(rpy.data(), rpy.data() + 3, m.rpy);
  std::copy(position.data(), position.data() + 3, m.position);
  std::copy(R_static.data(), R_static.data() + 9, m.R_static);
  if (tilt) m.tilt = schedule(where, *tilt);
  if (translation) m.translation = schedule(where, *translation);
  return m;
}

// The contact of `cs` as one fresh NumPy block (exporting an array costs about a microsecond: the
// caller takes views), row-major in this order: X (N + M, 6), F (N + M, 3), pen (N,), coef (N,),
// wrench_tool (6,), wrench_world (6,), touched (n_obstacles,) as 0 / 1, R_sw (3, 3), p_sw (3,),
// R_tool (3, 3), p_tool (3,), then the elastic energy [J], the normal force [N] and the number
// of obstacles touched (wbc.sim.contact.ContactModel.result reads it).
nb::object contact_block(const ContactState& cs) {
  const std::size_t n_obs = cs.touched.size();
  const std::size_t n = cs.X.size() + cs.F.size() + cs.pen.size() + cs.coef.size() + 12 + n_obs +
                        24 + 3;
  auto* block = new double[n];
  nb::capsule owner(block, [](void* q) noexcept { delete[] static_cast<double*>(q); });
  double* at = block;
  auto put = [&at](const double* from, std::size_t k) { at = std::copy(from, from + k, at); };
  put(cs.X.data(), cs.X.size());
  put(cs.F.data(), cs.F.size());
  put(cs.pen.data(), cs.pen.size());
  put(cs.coef.data(), cs.coef.size());
  put(cs.wrench_tool, 6);
  put(cs.wrench_world, 6);
  for (unsigned char touched : cs.touched) *at++ = touched ? 1.0 : 0.0;
  put(cs.R_sw, 9);
  put(cs.p_sw, 3);
  put(cs.R_tool, 9);
  put(cs.p_tool, 3);
  *at++ = cs.elastic_energy;
  *at++ = cs.force_normal;
  *at++ = cs.n_touched;
  const std::size_t shape[1] = {n};
  return nb::cast(Array(block, 1, shape, owner), nb::rv_policy::move);
}


// A contact model written in Python: f(t, R, p, v, w) returns an object with `wrench_tool` (6,)
// [N, N m] and `force_normal` [N]; the object is kept as `last_contact`.
void set_contact_function(PyPlant& p, nb::callable fn) {
  PyPlant* self = &p;
  p.core.set_contact_function([self, fn](double t, const double* R, const double* pos,
                                         const double* v, const double* w, double* wrench,
                                         double* force_normal) {
    nb::object result = fn(t, copy_array(R, {3, 3}), copy_array(pos, {3}), copy_array(v, {3}),
                           copy_array(w, {3}));
    const auto arr = nb::cast<nb::ndarray<const double, nb::device::cpu>>(
        result.attr("wrench_tool"));
    if (arr.size() != 6) throw nb::value_error("a contact model's wrench_tool must have 6 values");
    for (std::size_t k = 0; k < 6; ++k) wrench[k] = arr.data()[k * arr.stride(0)];
    *force_normal = nb::cast<double>(result.attr("force_normal"));
    self->last_contact = result;
  });
}

}  // namespace

namespace {

void bind_plant(nb::module_& m) {
  nb::enum_<Servo>(m, "Servo", "How the command becomes joint torques (wbc.model.servos).")
      .value("TORQUE", Servo::Torque)
      .value("PD", Servo::Pd)
      .value("COMPUTED_TORQUE", Servo::ComputedTorque)
      .value("VELOCITY", Servo::Velocity);
  nb::enum_<PeriodStop>(m, "PeriodStop", "Why a control period ended early.")
      .value("NONE", PeriodStop::None)
      .value("NORMAL_FORCE", PeriodStop::NormalForce)
      .value("LATERAL_FORCE", PeriodStop::LateralForce)
      .value("NON_FINITE_STATE", PeriodStop::NonFiniteState)
      .value("DIVERGED", PeriodStop::Diverged);

  nb::class_<SurfaceMotion>(m, "SurfaceMotion",
                            "The surface frame's pose and twist over time (src/surface_motion.hpp).")
      .def(
          "__init__",
          [](SurfaceMotion* self, In rpy, In position, In R_static,
             std::optional<ScheduleArgs> tilt, std::optional<ScheduleArgs> translation) {
            new (self) SurfaceMotion(make_motion(rpy, position, R_static, tilt, translation));
          },
          nb::arg("rpy"), nb::arg("position"), nb::arg("R_static"), nb::arg("tilt").none(),
          nb::arg("translation").none(),
          "Base URDF roll-pitch-yaw [rad], position [m], its rotation (3, 3), and the tilt "
          "(added to rpy) and translation (added to position) schedules, or None.")
      .def(
          "state",
          [](const SurfaceMotion& m, double t) {
            double R[9], p[3], v[3], w[3];
            m.state(t, R, p, v, w);
            return nb::make_tuple(copy_array(R, {3, 3}), copy_array(p, {3}), copy_array(v, {3}),
                                  copy_array(w, {3}));
          },
          nb::arg("t"),
          "(R_surface_to_world, p_surface_in_world [m], v_surface_origin_world [m/s], "
          "w_surface_world [rad/s]) at t [s].");

  nb::class_<PyScene>(m, "ContactScene",
                      "The contact's scene (wbc.sim.contact.ContactModel; src/contact_scene.hpp).")
      .def(
          "__init__", &init_scene,
          nb::arg("points"), nb::arg("weights"), nb::arg("n_face"), nb::arg("ball_center"),
          nb::arg("ball_radius"), nb::arg("side_reach"), nb::arg("k_base"),
          nb::arg("k_schedule").none(), nb::arg("k_sheet"), nb::arg("damping"), nb::arg("mu"),
          nb::arg("v_eps"), nb::arg("defects"), nb::arg("regions"), nb::arg("obstacles"),
          nb::arg("timed"), nb::arg("surface"),
          "Tool points, surface (its motion, stiffness, defects, regions) and obstacles (table "
          "and timed rows); schedules are (times, values, slopes).")
      .def(
          "evaluate",
          [](PyScene& s, double t, In R_tool, In p_tool, In v_tool, In w_tool) {
            need_size("ContactScene.evaluate", "R_tool", R_tool.size(), 9);
            need_size("ContactScene.evaluate", "p_tool", p_tool.size(), 3);
            need_size("ContactScene.evaluate", "v_tool", v_tool.size(), 3);
            need_size("ContactScene.evaluate", "w_tool", w_tool.size(), 3);
            std::copy(R_tool.data(), R_tool.data() + 9, s.state.R_tool);
            std::copy(p_tool.data(), p_tool.data() + 3, s.state.p_tool);
            evaluate_scene(s.scene, t, R_tool.data(), p_tool.data(), v_tool.data(),
                           w_tool.data(), s.state);
            return contact_block(s.state);
          },
          nb::arg("t"), nb::arg("R_tool"), nb::arg("p_tool"), nb::arg("v_tool"),
          nb::arg("w_tool"),
          "The contact at t [s] of the tool at (R_tool (3, 3) C-ordered, p_tool [m]) moving at "
          "v_tool [m/s], w_tool [rad/s] (world), as one block (see contact_block in "
          "src/plant_bindings.cpp; wbc.sim.contact.ContactModel.result reads it).");

  nb::class_<PyPlant>(m, "PlantCore",
                      "The plant's control period in one call (the engine of "
                      "wbc.sim.plant.Plant; see src/plant.hpp).")
      .def(nb::init<nb::object, std::size_t, double>(), nb::arg("model"), nb::arg("tool_frame"),
           nb::arg("dt"), "model: a pinocchio.Model; tool_frame: its frame index; dt [s].")
      .def(
          "set_servo",
          [](PyPlant& p, Servo s, double kp, double kd, double gain) {
            p.core.set_servo(s, kp, kd, gain);
          },
          nb::arg("servo"), nb::arg("kp"), nb::arg("kd"), nb::arg("gain"),
          "kp [1/s^2], kd [1/s] (PD, COMPUTED_TORQUE), gain [1/s] (VELOCITY).")
      .def(
          "set_friction",
          [](PyPlant& p, bool enabled, In b, In c, In v_s) {
            need_size("PlantCore.set_friction", "b", b.size(), p.nv());
            need_size("PlantCore.set_friction", "c", c.size(), p.nv());
            need_size("PlantCore.set_friction", "v_s", v_s.size(), p.nv());
            p.core.set_friction(enabled, b.data(), c.data(), v_s.data());
          },
          nb::arg("enabled"), nb::arg("b"), nb::arg("c"), nb::arg("v_s"),
          "Joint friction b [N m s/rad], c [N m], v_s [rad/s].")
      .def(
          "set_tau_max",
          [](PyPlant& p, In tau_max) {
            need_size("PlantCore.set_tau_max", "tau_max", tau_max.size(), p.nv());
            p.core.set_tau_max(tau_max.data());
          },
          nb::arg("tau_max"), "Torque limits [N m].")
      .def(
          "set_disturbance",
          [](PyPlant& p, In amp, double omega, In phase) {
            need_size("PlantCore.set_disturbance", "amp", amp.size(), p.nv());
            need_size("PlantCore.set_disturbance", "phase", phase.size(), p.nv());
            p.core.set_disturbance(amp.data(), omega, phase.data());
          },
          nb::arg("amp"), nb::arg("omega"), nb::arg("phase"),
          "Joint disturbance amp sin(omega t + phase) [N m], omega [rad/s].")
      .def(
          "set_command_delay", [](PyPlant& p, int steps) { p.core.set_command_delay(steps); },
          nb::arg("steps"), "The command is applied this many plant steps late.")
      .def(
          "set_contact", [](PyPlant& p, const PyScene& s) { p.core.set_contact(s.scene); },
          nb::arg("scene"), "The contact's scene (a ContactScene, copied).")
      .def("set_contact_function", &set_contact_function, nb::arg("fn"),
           "A contact model written in Python: fn(t, R, p, v, w) -> object with wrench_tool "
           "(6,) [N, N m] and force_normal [N] (called every plant step: the slower path).")
      .def(
          "set_sensor",
          [](PyPlant& p, double alpha, In to_sensor) {
            need_size("PlantCore.set_sensor", "wrench_tool_to_sensor", to_sensor.size(), 36);
            p.core.set_sensor(alpha, to_sensor.data());
          },
          nb::arg("alpha"), nb::arg("wrench_tool_to_sensor"),
          "The sensor's low-pass gain per plant step [-] and the (6, 6) map of a tool wrench "
          "into the sensor frame.")
      .def(
          "set_safety",
          [](PyPlant& p, double max_normal, double max_lateral) {
            p.core.set_safety(max_normal, max_lateral);
          },
          nb::arg("max_normal_force"), nb::arg("max_lateral_force"), "Safety limits [N].")
      .def(
          "reset",
          [](PyPlant& p, In q0, In v0, InBool implicit, bool evaluate_contact) {
            need_size("PlantCore.reset", "q0", q0.size(), p.nq());
            need_size("PlantCore.reset", "v0", v0.size(), p.nv());
            need_size("PlantCore.reset", "implicit", implicit.size(), p.nv());
            p.last_contact = nb::none();
            p.core.reset(q0.data(), v0.data(), implicit.data(), evaluate_contact);
          },
          nb::arg("q0"), nb::arg("v0"), nb::arg("implicit"), nb::arg("evaluate_contact"),
          "Start at q0 [rad], v0 [rad/s]; implicit: the joints whose friction is stepped "
          "implicitly.")
      .def(
          "reset_sensor",
          [](PyPlant& p, In wrench) {
            need_size("PlantCore.reset_sensor", "wrench", wrench.size(), 6);
            p.core.reset_sensor(wrench.data());
          },
          nb::arg("wrench_in_sensor"), "The sensor filter's state [N, N m], sensor frame.")
      .def(
          "run",
          [](PyPlant& p, In command, int n_steps, bool with_sensor, bool check_safety) {
            need_size("PlantCore.run", "command", command.size(), p.nv());
            const PeriodResult r = p.core.run(command.data(), n_steps, with_sensor, check_safety);
            return std::make_tuple(r.steps, r.stop, r.value, r.joint);
          },
          nb::arg("command"), nb::arg("n_steps"), nb::arg("with_sensor"), nb::arg("check_safety"),
          "Hold the command over n_steps plant steps: (steps taken, PeriodStop, the value that "
          "crossed its limit [N] or [rad/s], the joint that diverged or -1).")
      .def(
          "set_divergence_speeds",
          [](PyPlant& p, In v_diverged) {
            need_size("PlantCore.set_divergence_speeds", "v_diverged", v_diverged.size(), p.nv());
            p.core.set_divergence_speeds(v_diverged.data());
          },
          nb::arg("v_diverged"),
          "Joint speeds [rad/s] beyond which the state has diverged, checked with its "
          "finiteness at the end of every period run with check_safety.")
      .def_static(
          "low_pass_step",
          [](nb::ndarray<double, nb::c_contig, nb::device::cpu> y, In u, double alpha) {
            need_size("PlantCore.low_pass_step", "y", y.size(), 6);
            need_size("PlantCore.low_pass_step", "u", u.size(), 6);
            PlantCore::low_pass_step(y.data(), u.data(), alpha);
          },
          nb::arg("y").noconvert(), nb::arg("u"), nb::arg("alpha"),
          "One step of the sensor's first-order filter, y += alpha (u - y), in place.")
      .def_prop_ro("t", [](const PyPlant& p) { return p.core.t(); }, "Time [s].")
      .def_prop_ro("step_index", [](const PyPlant& p) { return p.core.step_index(); })
      .def_prop_ro("q", [](const PyPlant& p) { return copy_array(p.core.q(), {p.nq()}); })
      .def_prop_ro("v", [](const PyPlant& p) { return copy_array(p.core.v(), {p.nv()}); })
      .def_prop_ro("a", [](const PyPlant& p) { return copy_array(p.core.a(), {p.nv()}); })
      .def_prop_ro("tau", [](const PyPlant& p) { return copy_array(p.core.tau(), {p.nv()}); })
      .def_prop_ro("applied_command",
                   [](const PyPlant& p) -> nb::object {
                     const double* c = p.core.applied_command();
                     if (!c) return nb::none();
                     return copy_array(c, {p.nv()});
                   })
      .def_prop_ro("contact_evaluated",
                   [](const PyPlant& p) { return p.core.contact().evaluated; })
      .def_prop_ro("wrench_contact_tool",
                   [](const PyPlant& p) { return copy_array(p.core.contact().wrench_tool, {6}); })
      .def_prop_ro("force_normal", [](const PyPlant& p) { return p.core.contact().force_normal; })
      .def_prop_ro("last_contact", [](const PyPlant& p) { return p.last_contact; },
                   "The last result of a Python contact model (None otherwise).")
      .def(
          "contact_block", [](const PyPlant& p) { return contact_block(p.core.contact()); },
          "The contact at the current state, as ContactScene.evaluate's block.")
      .def(
          "state_block",
          [](const PyPlant& p) {
            const std::size_t nq = p.nq(), nv = p.nv();
            const ContactState& cs = p.core.contact();
            std::vector<double> b;
            b.reserve(1 + nq + 3 * nv + 8);
            b.push_back(p.core.t());
            b.insert(b.end(), p.core.q(), p.core.q() + nq);
            b.insert(b.end(), p.core.v(), p.core.v() + nv);
            b.insert(b.end(), p.core.a(), p.core.a() + nv);
            b.insert(b.end(), p.core.tau(), p.core.tau() + nv);
            b.insert(b.end(), cs.wrench_tool, cs.wrench_tool + 6);
            b.push_back(cs.force_normal);
            b.push_back(cs.evaluated ? 1.0 : 0.0);
            return copy_array(b.data(), {b.size()});
          },
          "The state as one block: t [s], q (nq,), v, a, tau (nv,), the contact wrench on the "
          "tool (6,), the normal force [N], 1 if the contact was evaluated (else 0).")
      .def_prop_ro("sensor_filtered",
                   [](const PyPlant& p) { return copy_array(p.core.sensor_filtered(), {6}); })
      .def_prop_ro("sensor_input",
                   [](const PyPlant& p) { return copy_array(p.core.sensor_input(), {6}); })
      .def(
          "external_torque",
          [](const PyPlant& p) {
            std::vector<double> out(p.nv());
            p.core.external_torque(out.data());
            return copy_array(out.data(), {p.nv()});
          },
          "The contact's joint torque J^T F [N m] at the current state (zero without load).");
}

}  // namespace

WBC_CORE_PART(plant, bind_plant);

}  // namespace wbc
