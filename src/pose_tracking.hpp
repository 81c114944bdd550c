// The rows of the pose_tracking and posture tasks (wbc.control.tasks.pose_tracking.PoseTracking,
// wbc.control.tasks.posture.Posture), Solanes et al. 2018, eq. (37) and (38).
//
// pose_tracking, on the selected axes of the pose [x, y, z, roll, pitch, yaw] [m, rad]:
//   J qdd = p_ref'' + K_Tv e' + K_Tp e + sign(e' + K_Tp / K_Tv e) u_T+  [- J' q']       (37)
// with e = p_ref - p (angles wrapped into [-pi, pi)) and J the analytic Jacobian (eq. 4).
// posture, on every joint: qdd = K_3p (q0 - q) - K_3v q'                                  (38)
// with the configuration error q0 - q, for a model whose joints are all revolute or prismatic
// (a vector space: the difference on the manifold is the subtraction).
//
// The operations run in the order of the NumPy code, so that the rows are the same bit for bit.
#pragma once

#include <cstddef>
#include <vector>

namespace wbc {

// wbc.model.rpy.wrap_angle: (x + pi) mod 2 pi - pi [rad], with NumPy's floor modulo (the result of the
// modulo has the sign of the divisor), so that the angle lies in [-pi, pi).
double wrap_angle(double x);

// The gains of eq. (37), read every tick (they may be tuned between ticks).
struct PoseTrackingGains {
  double kp = 3.0;                 // K_Tp [1/s^2]
  double kv = 5.0;                 // K_Tv [1/s]
  double switching_gain = 0.0;     // u_T+ [m/s^2 or rad/s^2]; 0 disables the switching term
  bool drift_compensation = true;  // subtract J' q' (eq. 3)
};

// A row-major (or strided) block of doubles: element (i, j) at data[i * row_stride + j *
// col_stride], strides in elements.
struct StridedRows {
  double* data;
  std::ptrdiff_t row_stride, col_stride;
};

struct PoseTracking {
  std::vector<std::size_t> axes;  // the tracked rows of the pose, 0..5 (x y z roll pitch yaw)

  // Eq. (37) at one tick. pose_ref, pose_rate_ref, pose_acc_ref: the reference p, p', p'' (6,)
  // [m, rad, /s, /s^2]; pose_tool, pose_rate_tool (6,): the tool's pose and its rate;
  // drift_analytic (6,): J' q' [m/s^2, rad/s^2]; jacobian_analytic: J (6, nv) row-major.
  // Writes the rows A (axes, nv) (the columns of qdd), b (axes,), the error e and its rate e'
  // (axes,) [m, rad, /s].
  void rows(const double* pose_ref, const double* pose_rate_ref, const double* pose_acc_ref,
            const double* pose_tool, const double* pose_rate_tool, const double* drift_analytic,
            const double* jacobian_analytic, std::size_t nv, const PoseTrackingGains& gains,
            StridedRows A, double* b, double* error, double* error_rate) const;
};

struct Posture {
  std::vector<double> q0;  // the target configuration [rad] (a vector-space model: nq = nv)

  // The configuration error q0 - q [rad] (one value per joint), for revolute and prismatic
  // joints.
  void error(const double* q, double* error) const;

  // Eq. (38): b = K_3p error - K_3v v [rad/s^2] from the error [rad] and v [rad/s] (nv values;
  // the rows A_3 = I are constant). kp = K_3p [1/s^2], kv = K_3v [1/s].
  static void rows(std::size_t nv, const double* error, const double* v, double kp, double kv,
                   double* b);
};

}  // namespace wbc
