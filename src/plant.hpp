// The plant's control period in one call (wbc.sim.plant, wbc.sim.simulator): every plant step
// of one period, with the servo, joint friction, command delay, disturbance, contact, forward
// dynamics and integration, the sensor's low-pass filter and the safety limits.
//
// Conventions (those of wbc.sim.plant): SI units; q [rad], v [rad/s], a [rad/s^2], tau [N m].
// Semi-implicit Euler on the configuration manifold, v+ = v + a dt, q+ = integrate(q, v+ dt). The
// joint friction f(v) = -(b v + c tanh(v / v_s)) is stepped explicitly, or, on the joints marked
// implicit, as the damper -D v+ with the secant D = b + c tanh(v / v_s) / v >= 0 taken at the next
// velocity: (M + dt D) a = M a_explicit. Wrenches are [F; tau], the one the environment exerts on
// the tool, about the tool origin.
//
// This header does not include Pinocchio (the implementation does), so that the bindings compile
// fast.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

#include "contact_scene.hpp"

namespace pinocchio {
template <typename Scalar, int Options, template <typename, int> class JointCollectionTpl>
struct ModelTpl;
template <typename Scalar, int Options>
struct JointCollectionDefaultTpl;
}  // namespace pinocchio

namespace wbc {

using PinocchioModel = pinocchio::ModelTpl<double, 0, pinocchio::JointCollectionDefaultTpl>;

// How the command becomes joint torques (wbc.model.servos; Torque: the command is the torque).
enum class Servo : int { Torque = 0, Pd = 1, ComputedTorque = 2, Velocity = 3 };

// Why a period ended early (wbc.core.stop.StopKind NORMAL_FORCE, LATERAL_FORCE), or that the state
// diverged by its end (wbc.core.stop.StopKind.DIVERGED: a NaN or infinite configuration, or a joint
// faster than its divergence limit).
enum class PeriodStop : int {
  None = 0,
  NormalForce = 1,
  LateralForce = 2,
  NonFiniteState = 3,
  Diverged = 4
};

// A contact model given as a function: (t [s], R_tool_to_world row-major (3, 3), p_tool [m],
// v_tool_origin_world [m/s], w_tool_world [rad/s]) -> wrench on the tool in tool axes (6,) and the
// normal force [N], written into its last two arguments.
using ContactFunction = std::function<void(double, const double*, const double*, const double*,
                                           const double*, double*, double*)>;

struct PeriodResult {
  int steps = 0;  // plant steps taken
  PeriodStop stop = PeriodStop::None;
  double value = 0.0;  // the quantity that crossed its limit [N] or [rad/s]
  int joint = -1;      // the joint that diverged (Diverged), else -1
};

class PlantCore {
 public:
  // model: the plant's Pinocchio model (kept by the caller while this lives); tool_frame: the
  // tool's frame index; dt: plant step [s].
  PlantCore(const PinocchioModel& model, std::size_t tool_frame, double dt);
  ~PlantCore();
  PlantCore(const PlantCore&) = delete;
  PlantCore& operator=(const PlantCore&) = delete;

  int nq() const;
  int nv() const;

  // Servo gains: kp [1/s^2], kd [1/s] (Pd, ComputedTorque), gain g [1/s] (Velocity).
  void set_servo(Servo servo, double kp, double kd, double gain);
  // Joint friction b [N m s/rad], c [N m], v_s [rad/s] (nv each); enabled: applied at all.
  void set_friction(bool enabled, const double* b, const double* c, const double* v_s);
  // Torque limits [N m] (nv), finite or infinite.
  void set_tau_max(const double* tau_max);
  // Joint disturbance amp sin(omega t + phase) [N m] (amp, phase: nv), omega [rad/s].
  void set_disturbance(const double* amp, double omega, const double* phase);
  // The command is applied this many plant steps late (0: at once).
  void set_command_delay(int steps);
  void set_contact(ContactScene scene);
  void set_contact_function(ContactFunction fn);
  // The sensor's low-pass gain alpha [-] per step and the 6x6 map of a tool wrench to the sensor
  // frame (row-major); the filter runs only in run(..., with_sensor = true).
  void set_sensor(double alpha, const double* wrench_tool_to_sensor);
  // Safety limits on the true normal force and the lateral force hypot(F_x, F_y) [N], checked
  // after every step of run(..., check_safety = true).
  void set_safety(double max_normal_force, double max_lateral_force);
  // Joint speeds [rad/s] (nv) beyond which the integration has diverged, checked at the end of
  // every period of run(..., check_safety = true) with the state's finiteness; null: not checked.
  void set_divergence_speeds(const double* v_diverged);

  // Start at q0 [rad], v0 [rad/s]; implicit: the joints whose friction is stepped implicitly
  // (nv); evaluate_contact: evaluate the contact of the initial state (else no load until the
  // first step).
  void reset(const double* q0, const double* v0, const bool* implicit, bool evaluate_contact);
  // The sensor filter's state and input, a wrench in the sensor frame (6) [N, N m].
  void reset_sensor(const double* wrench_in_sensor);

  // Hold `command` (nv: [rad/s^2] or [N m]) over n_steps plant steps; stops early at a crossed
  // safety limit.
  PeriodResult run(const double* command, int n_steps, bool with_sensor, bool check_safety);

  // One step of the sensor's first-order filter y += alpha (u - y) (6 values).
  static void low_pass_step(double* y, const double* u, double alpha);

  double t() const;
  long step_index() const;
  const double* q() const;
  const double* v() const;
  const double* a() const;
  const double* tau() const;
  const double* applied_command() const;  // null before the first step
  const ContactState& contact() const;
  const double* sensor_filtered() const;  // (6,) the filter's output, sensor frame
  const double* sensor_input() const;     // (6,) the last wrench it was given
  // The contact's joint torque J^T F [N m] at the current state (zero without load).
  void external_torque(double* out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wbc
