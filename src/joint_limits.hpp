// The joint_limits task's bounds (wbc.control.tasks.limits.JointLimits): joint position, velocity and
// acceleration limits as one box on the joint accelerations qdd [rad/s^2].
//
// With look-ahead T = max(T_h, dt) and control period dt [s]:
// - position: q + v T + 1/2 qdd T^2 in [q_min, q_max], i.e. qdd in 2 (q_min,max - q - v T) / T^2,
//   and the braking (viability) bound: after the step the joint can still stop before the limit
//   with the deceleration b qdd_max, v + qdd dt <= sqrt(2 b qdd_max (q_max - q - v dt)) (and
//   symmetrically at q_min);
// - velocity: v + qdd dt in [-v_max, v_max];
// - acceleration: |qdd| <= qdd_max.
// The position and velocity bounds are clipped into the acceleration bounds; when the bounds
// cross (the joint cannot stop in time) the box collapses to the bound that brakes hardest.
#pragma once

#include <vector>

namespace wbc {

struct JointLimits {
  bool position = true, velocity = true, acceleration = true;
  double T = 0.2;   // look-ahead [s]
  double dt = 0.0;  // control period [s]
  std::vector<double> q_min, q_max;  // [rad], margins applied
  std::vector<double> v_max;         // [rad/s]
  std::vector<double> a_max;         // [rad/s^2], inf without a limit
  std::vector<double> brake;         // 2 b qdd_max [rad/s^2] (0 without an acceleration limit)

  // The bounds lower, upper [rad/s^2] on qdd at q [rad], v [rad/s], and the error: the distance
  // to the nearest position limit [rad] (negative outside). Every array has one value per joint.
  void bounds(const double* q, const double* v, double* lower, double* upper,
              double* error) const;
};

}  // namespace wbc
