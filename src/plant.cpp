// The plant's control period (plant.hpp). Pinocchio's algorithms are called with the argument
// types its shared library already instantiates (Eigen::Ref<const Eigen::VectorXd> for aba,
// rnea, crba, forwardKinematics; Eigen::VectorXd for integrate and difference), so that this
// file compiles in seconds and runs the same code as the Python bindings.
#include "plant.hpp"

#include <pinocchio/algorithm/aba.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>


namespace wbc {

namespace {

using Eigen::VectorXd;
using ConstRef = Eigen::Ref<const VectorXd>;
using Vector6 = Eigen::Matrix<double, 6, 1>;

// A row-major (3, 3) copy of a rotation.
void row_major(const Eigen::Matrix3d& R, double out[9]) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) out[3 * r + c] = R(r, c);
}

}  // namespace

struct PlantCore::Impl {
  const pinocchio::Model& model;
  pinocchio::Data data;      // dynamics and the contact's kinematics
  pinocchio::Data data_servo;  // the servo's inverse dynamics
  pinocchio::Data data_load;   // the contact's joint torque
  std::size_t tool_frame;
  pinocchio::JointIndex tool_joint;
  pinocchio::SE3 tool_in_joint;  // the tool frame's placement in its parent joint
  double dt;
  int nv;

  // actuation
  Servo servo = Servo::Pd;
  double kp = 0.0, kd = 0.0, gain = 0.0;
  VectorXd q_ref, v_ref;  // the pd/computed_torque references, the velocity servo's command
  VectorXd tau_max;
  // friction
  bool friction = false, any_implicit = false;
  VectorXd b, c, v_s, inv_v_s;
  std::vector<bool> implicit;
  // disturbance
  bool disturbed = false;
  VectorXd amp, phase;
  double omega = 0.0;
  // command delay: a ring of `delay` commands
  int delay = 0, delay_next = 0;
  Eigen::MatrixXd delay_line;  // (nv, delay)
  // contact
  bool has_scene = false;
  ContactScene scene;
  ContactFunction contact_fn;
  ContactState contact;
  std::vector<pinocchio::Force> fext;
  // sensor and safety
  double alpha = 1.0;
  double to_sensor[36] = {0};
  double y[6] = {0}, u[6] = {0};
  double max_normal = 0.0, max_lateral = 0.0;
  VectorXd v_diverged;  // empty: no divergence check
  // state
  long step = 0;
  VectorXd q, v, a, tau, applied;
  bool has_applied = false;
  // work
  VectorXd total, cmd, dq, e_q, acc;
  Eigen::MatrixXd M, K;
  pinocchio::Data::Matrix6x J;

  Impl(const pinocchio::Model& m, std::size_t frame, double step_s)
      : model(m), data(m), data_servo(m), data_load(m), tool_frame(frame), dt(step_s), nv(m.nv) {
    if (frame >= model.frames.size())
      throw std::invalid_argument("tool frame index " + std::to_string(frame) +
                                  " is not a frame of the model");
    tool_joint = model.frames[frame].parentJoint;
    tool_in_joint = model.frames[frame].placement;
    tau_max = VectorXd::Constant(nv, std::numeric_limits<double>::infinity());
    b = c = VectorXd::Zero(nv);
    v_s = inv_v_s = VectorXd::Ones(nv);
    implicit.assign(nv, false);
    amp = phase = VectorXd::Zero(nv);
    q = pinocchio::neutral(model);
    v = a = tau = applied = VectorXd::Zero(nv);
    q_ref = q;
    v_ref = VectorXd::Zero(nv);
    total = cmd = dq = e_q = acc = VectorXd::Zero(nv);
    fext.assign(model.njoints, pinocchio::Force::Zero());
    J = pinocchio::Data::Matrix6x::Zero(6, nv);
  }

  bool loaded() const {
    if (!contact.evaluated) return false;
    for (double w : contact.wrench_tool)
      if (w != 0.0) return true;
    return false;
  }

  // The contact's wrench carried to the tool's parent joint, joint axes [N, N m].
  pinocchio::Force joint_wrench() const {
    const Vector6 w = Eigen::Map<const Vector6>(contact.wrench_tool);
    return tool_in_joint.act(pinocchio::Force(w));
  }

  // J^T F of the current state [N m] (the torque aba applies for the contact).
  void external_torque(VectorXd& out) {
    J.setZero();
    pinocchio::computeJointJacobian(model, data_load, ConstRef(q), tool_joint, J);
    out.noalias() = J.transpose() * joint_wrench().toVector();
  }

  // The command of the step after the delay line (the one entered `delay` steps ago).
  void delayed(const double* command) {
    const Eigen::Map<const VectorXd> c_in(command, nv);
    if (delay == 0) {
      cmd = c_in;
      return;
    }
    cmd = delay_line.col(delay_next);
    delay_line.col(delay_next) = c_in;
    delay_next = (delay_next + 1) % delay;
  }

  // The servo's joint torques for this step; advances its references (wbc.model.servos).
  void servo_torque() {
    if (servo == Servo::Torque) {
      tau = cmd;
      return;
    }
    const bool feed_forward = servo != Servo::Pd && loaded();
    if (servo == Servo::Velocity) {
      acc = gain * (v_ref - v);
      tau = pinocchio::rnea(model, data_servo, ConstRef(q), ConstRef(v), ConstRef(acc));
      v_ref = v_ref + cmd * dt;
    } else {  // Pd, ComputedTorque: computed torque on the integrated reference
      pinocchio::difference(model, q, q_ref, e_q);
      acc = cmd + kd * (v_ref - v) + kp * e_q;
      tau = pinocchio::rnea(model, data_servo, ConstRef(q), ConstRef(v), ConstRef(acc));
      v_ref = v_ref + cmd * dt;
      dq = v_ref * dt;
      VectorXd next(model.nq);
      pinocchio::integrate(model, q_ref, dq, next);
      q_ref = next;
    }
    if (feed_forward) {
      VectorXd load(nv);
      external_torque(load);
      tau -= load;
    }
  }

  // Evaluate the contact at the current state (wbc.sim.plant.Plant._contact_state).
  void evaluate_contact() {
    if (!has_scene && !contact_fn) return;
    pinocchio::forwardKinematics(model, data, ConstRef(q), ConstRef(v));
    const pinocchio::SE3& oMf = pinocchio::updateFramePlacement(model, data, tool_frame);
    const pinocchio::Motion vel =
        pinocchio::getFrameVelocity(model, data, tool_frame, pinocchio::LOCAL);
    const Eigen::Matrix3d& R = oMf.rotation();
    const Eigen::Vector3d v_world = R * vel.linear();
    const Eigen::Vector3d w_world = R * vel.angular();
    ContactState& cs = contact;
    row_major(R, cs.R_tool);
    for (int k = 0; k < 3; ++k) cs.p_tool[k] = oMf.translation()[k];
    const double t_now = step * dt;
    cs.evaluated = true;
    if (!has_scene) {
      contact_fn(t_now, cs.R_tool, cs.p_tool, v_world.data(), w_world.data(), cs.wrench_tool,
                 &cs.force_normal);
      return;
    }
    evaluate_scene(scene, t_now, cs.R_tool, cs.p_tool, v_world.data(), w_world.data(), cs);
  }

  // One plant step with `command` held (wbc.sim.plant.Plant.advance).
  void advance(const double* command) {
    delayed(command);
    applied = cmd;
    has_applied = true;
    servo_torque();
    tau = tau.cwiseMax(-tau_max).cwiseMin(tau_max);
    total = tau;
    if (friction) {
      for (int j = 0; j < nv; ++j) {
        const double x = v[j] / v_s[j];
        total[j] = tau[j] + -(b[j] * v[j] + c[j] * std::tanh(x));
      }
    }
    if (disturbed) {
      const double wt = omega * (step * dt);
      for (int j = 0; j < nv; ++j) total[j] += amp[j] * std::sin(wt + phase[j]);
    }
    if (loaded()) {
      fext[tool_joint] = joint_wrench();
      a = pinocchio::aba(model, data, ConstRef(q), ConstRef(v), ConstRef(total), fext);
    } else {
      a = pinocchio::aba(model, data, ConstRef(q), ConstRef(v), ConstRef(total));
    }
    if (friction && any_implicit) {  // (M + dt D) a = M a_explicit
      M = pinocchio::crba(model, data, ConstRef(q));
      M.triangularView<Eigen::StrictlyLower>() = M.transpose();
      K = M;
      for (int j = 0; j < nv; ++j) {
        if (!implicit[j]) continue;
        const double x = v[j] / v_s[j];
        const double ratio = std::abs(x) > 1e-8 ? std::tanh(x) / x : 1.0;  // tanh(x) / x
        K(j, j) += dt * (b[j] + c[j] * inv_v_s[j] * ratio);
      }
      acc.noalias() = M * a;
      a = K.llt().solve(acc);
    }
    v = v + a * dt;
    dq = v * dt;
    VectorXd next(model.nq);
    pinocchio::integrate(model, q, dq, next);
    q = next;
    ++step;
    evaluate_contact();
  }
};

PlantCore::PlantCore(const PinocchioModel& model, std::size_t tool_frame, double dt)
    : impl_(std::make_unique<Impl>(model, tool_frame, dt)) {
  if (!(dt > 0.0)) throw std::invalid_argument("plant dt must be > 0 s");
}

PlantCore::~PlantCore() = default;

int PlantCore::nq() const { return impl_->model.nq; }
int PlantCore::nv() const { return impl_->nv; }

void PlantCore::set_servo(Servo servo, double kp, double kd, double gain) {
  impl_->servo = servo;
  impl_->kp = kp;
  impl_->kd = kd;
  impl_->gain = gain;
}

void PlantCore::set_friction(bool enabled, const double* b, const double* c, const double* v_s) {
  Impl& p = *impl_;
  p.b = Eigen::Map<const VectorXd>(b, p.nv);
  p.c = Eigen::Map<const VectorXd>(c, p.nv);
  p.v_s = Eigen::Map<const VectorXd>(v_s, p.nv);
  p.inv_v_s = p.v_s.cwiseInverse();
  p.friction = enabled && ((p.b.array() > 0).any() || (p.c.array() > 0).any());
}

void PlantCore::set_tau_max(const double* tau_max) {
  impl_->tau_max = Eigen::Map<const VectorXd>(tau_max, impl_->nv);
}

void PlantCore::set_disturbance(const double* amp, double omega, const double* phase) {
  Impl& p = *impl_;
  p.amp = Eigen::Map<const VectorXd>(amp, p.nv);
  p.phase = Eigen::Map<const VectorXd>(phase, p.nv);
  p.omega = omega;
  p.disturbed = (p.amp.array() != 0.0).any();
}

void PlantCore::set_command_delay(int steps) {
  if (steps < 0) throw std::invalid_argument("a command delay cannot be negative");
  impl_->delay = steps;
  impl_->delay_line = Eigen::MatrixXd::Zero(impl_->nv, steps);
  impl_->delay_next = 0;
}

void PlantCore::set_contact(ContactScene scene) {
  Impl& p = *impl_;
  size_state(scene, p.contact);
  p.scene = std::move(scene);
  p.has_scene = true;
}

void PlantCore::set_contact_function(ContactFunction fn) {
  impl_->contact_fn = std::move(fn);
  impl_->has_scene = false;
}

void PlantCore::set_sensor(double alpha, const double* wrench_tool_to_sensor) {
  impl_->alpha = alpha;
  std::copy(wrench_tool_to_sensor, wrench_tool_to_sensor + 36, impl_->to_sensor);
}

void PlantCore::set_safety(double max_normal_force, double max_lateral_force) {
  impl_->max_normal = max_normal_force;
  impl_->max_lateral = max_lateral_force;
}

void PlantCore::set_divergence_speeds(const double* v_diverged) {
  if (v_diverged)
    impl_->v_diverged = Eigen::Map<const VectorXd>(v_diverged, impl_->nv);
  else
    impl_->v_diverged.resize(0);
}

void PlantCore::reset(const double* q0, const double* v0, const bool* implicit,
                      bool evaluate_contact) {
  Impl& p = *impl_;
  p.q = Eigen::Map<const VectorXd>(q0, p.model.nq);
  p.v = Eigen::Map<const VectorXd>(v0, p.nv);
  p.a.setZero();
  p.tau.setZero();
  p.any_implicit = false;
  for (int j = 0; j < p.nv; ++j) {
    p.implicit[j] = implicit[j];
    p.any_implicit = p.any_implicit || implicit[j];
  }
  p.q_ref = p.q;  // the servos start at the measured state
  p.v_ref = p.v;
  if (p.delay > 0) {  // hold: no acceleration, or the torque that holds the initial state
    if (p.servo == Servo::Torque) {
      const VectorXd zero = VectorXd::Zero(p.nv);
      const VectorXd hold =
          pinocchio::rnea(p.model, p.data_servo, ConstRef(p.q), ConstRef(p.v), ConstRef(zero));
      p.delay_line.colwise() = hold;
    } else {
      p.delay_line.setZero();
    }
    p.delay_next = 0;
  }
  p.has_applied = false;
  p.step = 0;
  p.contact.evaluated = false;
  std::fill(std::begin(p.contact.wrench_tool), std::end(p.contact.wrench_tool), 0.0);
  p.contact.force_normal = 0.0;
  if (evaluate_contact) p.evaluate_contact();
}

void PlantCore::reset_sensor(const double* wrench_in_sensor) {
  for (int k = 0; k < 6; ++k) impl_->y[k] = impl_->u[k] = wrench_in_sensor[k];
}

void PlantCore::low_pass_step(double* y, const double* u, double alpha) {
  for (int k = 0; k < 6; ++k) y[k] += (u[k] - y[k]) * alpha;
}

PeriodResult PlantCore::run(const double* command, int n_steps, bool with_sensor,
                            bool check_safety) {
  Impl& p = *impl_;
  PeriodResult result;
  for (int i = 0; i < n_steps; ++i) {
    p.advance(command);
    ++result.steps;
    const ContactState& cs = p.contact;
    if (with_sensor) {
      for (int r = 0; r < 6; ++r) {
        double s = 0.0;
        for (int k = 0; k < 6; ++k) s += p.to_sensor[6 * r + k] * cs.wrench_tool[k];
        p.u[r] = s;
      }
      low_pass_step(p.y, p.u, p.alpha);
    }
    if (!check_safety) continue;
    if (cs.force_normal > p.max_normal) {
      result.stop = PeriodStop::NormalForce;
      result.value = cs.force_normal;
      break;
    }
    const double lateral = std::hypot(cs.wrench_tool[0], cs.wrench_tool[1]);
    if (lateral > p.max_lateral) {
      result.stop = PeriodStop::LateralForce;
      result.value = lateral;
      break;
    }
  }
  if (check_safety && result.stop == PeriodStop::None && p.v_diverged.size()) {
    // the end of the period: a NaN or infinite state, or the fastest joint relative to its
    // divergence speed (the first of equals; a NaN speed is no verdict, as NumPy's max gives)
    if (!p.q.allFinite()) {
      result.stop = PeriodStop::NonFiniteState;
      return result;
    }
    double worst = 0.0;
    int joint = -1;
    for (int j = 0; j < p.nv; ++j) {
      const double ratio = std::abs(p.v[j]) / p.v_diverged[j];
      if (std::isnan(ratio)) return result;
      if (joint < 0 || ratio > worst) {
        worst = ratio;
        joint = j;
      }
    }
    if (worst > 1.0) {
      result.stop = PeriodStop::Diverged;
      result.value = std::abs(p.v[joint]);
      result.joint = joint;
    }
  }
  return result;
}

double PlantCore::t() const { return impl_->step * impl_->dt; }
long PlantCore::step_index() const { return impl_->step; }
const double* PlantCore::q() const { return impl_->q.data(); }
const double* PlantCore::v() const { return impl_->v.data(); }
const double* PlantCore::a() const { return impl_->a.data(); }
const double* PlantCore::tau() const { return impl_->tau.data(); }
const double* PlantCore::applied_command() const {
  return impl_->has_applied ? impl_->applied.data() : nullptr;
}
const ContactState& PlantCore::contact() const { return impl_->contact; }
const double* PlantCore::sensor_filtered() const { return impl_->y; }
const double* PlantCore::sensor_input() const { return impl_->u; }

void PlantCore::external_torque(double* out) const {
  Eigen::Map<VectorXd> tau_ext(out, impl_->nv);
  if (!impl_->loaded()) {
    tau_ext.setZero();
    return;
  }
  VectorXd value(impl_->nv);
  impl_->external_torque(value);
  tau_ext = value;
}

}  // namespace wbc
