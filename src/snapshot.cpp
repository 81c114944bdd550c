// The controller's snapshot (snapshot.hpp). Pinocchio's algorithms are called with the argument
// types its shared library instantiates (Eigen::Ref<const Eigen::VectorXd>), as in plant.cpp.
#include "snapshot.hpp"

#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/multibody/data.hpp>
#include <pinocchio/multibody/model.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "rpy.hpp"

namespace wbc {

namespace {

using Eigen::VectorXd;
using ConstRef = Eigen::Ref<const VectorXd>;
using RowMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Rows6 = Eigen::Matrix<double, 6, Eigen::Dynamic, Eigen::RowMajor>;

}  // namespace

struct SnapshotCore::Impl {
  const pinocchio::Model& model;
  pinocchio::Data data;
  std::size_t tool_frame;
  int nv;
  VectorXd zero;
  pinocchio::Data::Matrix6x J;

  Impl(const pinocchio::Model& m, std::size_t frame)
      : model(m), data(m), tool_frame(frame), nv(m.nv) {
    if (frame >= model.frames.size())
      throw std::invalid_argument("tool frame index " + std::to_string(frame) +
                                  " is not a frame of the model");
    zero = VectorXd::Zero(nv);
    J = pinocchio::Data::Matrix6x::Zero(6, nv);
  }
};

SnapshotCore::SnapshotCore(const PinocchioModel& model, std::size_t tool_frame)
    : impl_(std::make_unique<Impl>(model, tool_frame)) {}

SnapshotCore::~SnapshotCore() = default;

int SnapshotCore::nq() const { return impl_->model.nq; }
int SnapshotCore::nv() const { return impl_->nv; }

bool SnapshotCore::compute(const double* q_in, const double* v_in, const double* jacobian_error,
                           const SnapshotArrays& out, double* pitch_out) {
  Impl& s = *impl_;
  const pinocchio::Model& model = s.model;
  pinocchio::Data& data = s.data;
  const int nv = s.nv;
  const Eigen::Map<const VectorXd> q(q_in, model.nq), v(v_in, nv);

  // kinematics with qdd = 0: the frame's acceleration is the drift J-dot v (Solanes eq. 3)
  pinocchio::forwardKinematics(model, data, ConstRef(q), ConstRef(v), ConstRef(s.zero));
  pinocchio::computeJointJacobians(model, data, ConstRef(q));
  const pinocchio::SE3& oMf = pinocchio::updateFramePlacement(model, data, s.tool_frame);
  s.J.setZero();
  pinocchio::getFrameJacobian(model, data, s.tool_frame, pinocchio::LOCAL, s.J);
  Eigen::Map<Rows6> J_local(out.J_local, 6, nv);
  J_local = s.J;
  if (jacobian_error)
    J_local.array() *= 1.0 + Eigen::Map<const Rows6>(jacobian_error, 6, nv).array();
  const Eigen::Matrix3d& R = oMf.rotation();
  const pinocchio::Motion acc =
      pinocchio::getFrameClassicalAcceleration(model, data, s.tool_frame, pinocchio::LOCAL);

  Eigen::Map<Eigen::Matrix<double, 4, 4, Eigen::RowMajor>> T(out.transform);
  T = oMf.toHomogeneousMatrix();
  Eigen::Map<Eigen::Matrix<double, 6, 1>>(out.acc_local) = acc.toVector();

  // world-aligned Jacobian and drift: the linear and angular blocks rotated together
  Eigen::Map<Rows6> J_world(out.J_world, 6, nv);
  J_world.topRows<3>().noalias() = R * J_local.topRows<3>();
  J_world.bottomRows<3>().noalias() = R * J_local.bottomRows<3>();
  const Eigen::Vector3d drift_lin = R * acc.linear();
  const Eigen::Vector3d drift_ang = R * acc.angular();

  // Solanes' angles of R = Rx Ry Rz (wbc.model.rpy._angles) and E^-1 (wbc.model.rpy._inv)
  const double pitch = std::asin(std::min(1.0, std::max(-1.0, R(0, 2))));
  const double roll = std::atan2(-R(1, 2), R(2, 2));
  const double yaw = std::atan2(-R(0, 1), R(0, 0));
  *pitch_out = pitch;
  const double ca = std::cos(roll), sa = std::sin(roll);
  const double cb = std::cos(pitch), sb = std::sin(pitch);
  if (!(std::abs(cb) >= kPitchSingularCos)) return false;  // NaN angles too
  Eigen::Matrix3d E_inv;
  E_inv << 1.0, sa * sb / cb, -ca * sb / cb, 0.0, ca, sa, 0.0, -sa / cb, ca / cb;

  const Eigen::Matrix<double, 6, 1> twist_world = J_world * v;
  const Eigen::Vector3d angle_rates = E_inv * twist_world.tail<3>();
  Eigen::Map<Rows6> J_analytic(out.J_analytic, 6, nv);
  J_analytic.topRows<3>() = J_world.topRows<3>();
  J_analytic.bottomRows<3>().noalias() = E_inv * J_world.bottomRows<3>();

  // E-dot at the angle rates (wbc.model.rpy._dot) and the analytic drift
  const double da = angle_rates[0], db = angle_rates[1];
  double E_dot_rows[9];
  rates_matrix_dot(ca, sa, cb, sb, da, db, E_dot_rows);
  const Eigen::Matrix3d E_dot =
      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(E_dot_rows);
  Eigen::Map<Eigen::Matrix<double, 6, 1>> drift(out.drift_analytic);
  drift.head<3>() = drift_lin;
  drift.tail<3>() = E_inv * (drift_ang - E_dot * angle_rates);

  for (int k = 0; k < 3; ++k) out.pose[k] = oMf.translation()[k];
  out.pose[3] = roll;
  out.pose[4] = pitch;
  out.pose[5] = yaw;
  for (int k = 0; k < 3; ++k) {
    out.pose_rate[k] = twist_world[k];
    out.pose_rate[3 + k] = angle_rates[k];
  }

  // joint-space inertia (crba fills the upper triangle) and the bias torques
  const Eigen::MatrixXd& M_upper = pinocchio::crba(model, data, ConstRef(q));
  Eigen::Map<RowMatrix> M(out.M, nv, nv);
  M = M_upper.selfadjointView<Eigen::Upper>();
  Eigen::Map<VectorXd>(out.h, nv) =
      pinocchio::nonLinearEffects(model, data, ConstRef(q), ConstRef(v));
  return true;
}

}  // namespace wbc
