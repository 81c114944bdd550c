// The per-tick kinematics and dynamics of the controller's model in one call
// (wbc.model.robot.RobotModel.snapshot, Solanes eq. 1-4): tool pose, Jacobians, drift, M, h.
//
// Frames: LOCAL is the tool frame; "world" rotates LOCAL's linear and angular blocks by R (the
// tool's orientation in world), about the tool origin. The angles are Solanes' roll-pitch-yaw of
// eq. (4), R = Rx(roll) Ry(pitch) Rz(yaw) (wbc.model.rpy), with omega_world = E(roll, pitch) rho_dot and
// the analytic Jacobian J_A = diag(I, E^-1) J_world. Units: [m], [rad], [s].
//
// No Pinocchio in this header (the implementation includes it), so that the bindings compile fast.
#pragma once

#include <cstddef>
#include <memory>

#include "plant.hpp"  // PinocchioModel

namespace wbc {

// Below this |cos(pitch)| the angles are singular: E^-1 is undefined in floating point
// (wbc.model.rpy.PITCH_SINGULAR_COS, exported from here).
constexpr double kPitchSingularCos = 1e-6;

// The angle rates multiply what a task asks of the tool's orientation by up to
// ||E^-1||_2 = sqrt(1 + |sin pitch|) / |cos pitch| (1 with the tool upright; the command grows at
// least as fast on the way to the singularity). The controller stops where it exceeds this
// amplification [-] (wbc.model.rpy.RATES_AMPLIFICATION_MAX gives the reasons for 10,
// wbc.model.rpy.check_rates_amplification is the check); the snapshot itself refuses only at
// kPitchSingularCos, so that any configuration short of the singularity has its kinematics.
constexpr double kRatesAmplificationMax = 10.0;

// |cos(pitch)| [-] at which ||E^-1||_2 reaches K = kRatesAmplificationMax: 1 - |sin pitch| =
// 1 / K^2, so |cos pitch| = sqrt(2 K^2 - 1) / K^2 (pitch 81.9 deg) (wbc.model.rpy.PITCH_STOP_COS,
// exported from here).
constexpr double kPitchStopCos = 0.14106735979665885;
// c^2 K^4 - (2 K^2 - 1) [-]: zero when c = sqrt(2 K^2 - 1) / K^2
constexpr double stop_cos_residual(double c, double k) {
  return c * c * k * k * k * k - (2.0 * k * k - 1.0);
}
static_assert(stop_cos_residual(kPitchStopCos, kRatesAmplificationMax) < 1e-9 &&
                  stop_cos_residual(kPitchStopCos, kRatesAmplificationMax) > -1e-9,
              "kPitchStopCos must be sqrt(2 K^2 - 1) / K^2 of kRatesAmplificationMax");

// Where the snapshot's arrays go, row-major (C order), sized for nv joints.
struct SnapshotArrays {
  double* transform;       // (4, 4) tool to world, homogeneous
  double* pose;            // (6,) [x, y, z [m], roll, pitch, yaw [rad]]
  double* pose_rate;       // (6,) [linear velocity world [m/s], angle rates [rad/s]]
  double* acc_local;       // (6,) classical acceleration of the tool at qdd = 0, LOCAL
  double* drift_analytic;  // (6,) J_A-dot v: [world linear; E^-1 (world angular - E_dot rho_dot)]
  double* J_local;     // (6, nv) tool frame
  double* J_world;     // (6, nv) world-aligned, about the tool origin
  double* J_analytic;  // (6, nv) diag(I, E^-1) J_world (Solanes eq. 4)
  double* M;           // (nv, nv) joint-space inertia, both triangles [kg m^2]
  double* h;           // (nv,) Coriolis, centrifugal and gravity torques [N m]
};

class SnapshotCore {
 public:
  SnapshotCore(const PinocchioModel& model, std::size_t tool_frame);
  ~SnapshotCore();
  SnapshotCore(const SnapshotCore&) = delete;
  SnapshotCore& operator=(const SnapshotCore&) = delete;

  int nq() const;
  int nv() const;

  // Fill `out` at q [rad], v [rad/s]; jacobian_error (6, nv) row-major, or null: J_local is
  // J_local (1 + E) elementwise (model error studies, Solanes 7.4). Returns false at the angles'
  // singularity (|cos pitch| < kPitchSingularCos or NaN); `pitch` [rad] is then set and the
  // outputs that need E^-1 are left unset.
  bool compute(const double* q, const double* v, const double* jacobian_error,
               const SnapshotArrays& out, double* pitch);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace wbc
