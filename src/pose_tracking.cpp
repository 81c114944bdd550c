// The rows of pose_tracking and posture (pose_tracking.hpp), in the operation order of
// wbc.control.tasks.pose_tracking and wbc.control.tasks.posture.
#include "pose_tracking.hpp"

#include <cmath>

namespace wbc {

namespace {

constexpr double kPi = 3.141592653589793;  // np.pi

// NumPy's floor modulo of doubles (np.remainder): fmod, then moved to the divisor's sign.
double floor_mod(double a, double b) {
  double mod = std::fmod(a, b);
  if (b == 0.0) return mod;
  if (mod != 0.0) {
    if ((b < 0.0) != (mod < 0.0)) mod += b;
  } else {
    mod = std::copysign(0.0, b);
  }
  return mod;
}

// np.sign: -1, 0 or 1, NaN for NaN.
double sign(double x) {
  if (x > 0.0) return 1.0;
  if (x < 0.0) return -1.0;
  return x == 0.0 ? 0.0 : x;
}

}  // namespace

double wrap_angle(double x) { return floor_mod(x + kPi, 2.0 * kPi) - kPi; }

void PoseTracking::rows(const double* pose_ref, const double* pose_rate_ref,
                        const double* pose_acc_ref, const double* pose_tool,
                        const double* pose_rate_tool, const double* drift_analytic,
                        const double* jacobian_analytic, std::size_t nv,
                        const PoseTrackingGains& gains, StridedRows A, double* b, double* error,
                        double* error_rate) const {
  const double kp = gains.kp, kv = gains.kv, u = gains.switching_gain;
  const double kp_over_kv = kp / kv;
  for (std::size_t i = 0; i < axes.size(); ++i) {
    const std::size_t k = axes[i];
    double e = pose_ref[k] - pose_tool[k];
    if (k >= 3) e = wrap_angle(e);  // an angle [rad]
    const double ed = pose_rate_ref[k] - pose_rate_tool[k];
    double bi = pose_acc_ref[k] + kv * ed + kp * e;
    if (u > 0.0) bi += sign(ed + kp_over_kv * e) * u;  // the switching term of eq. (37)
    if (gains.drift_compensation) bi -= drift_analytic[k];
    const double* J_row = jacobian_analytic + k * nv;
    double* A_row = A.data + static_cast<std::ptrdiff_t>(i) * A.row_stride;
    for (std::size_t j = 0; j < nv; ++j)
      A_row[static_cast<std::ptrdiff_t>(j) * A.col_stride] = J_row[j];
    b[i] = bi;
    error[i] = e;
    error_rate[i] = ed;
  }
}

void Posture::error(const double* q, double* error) const {
  for (std::size_t i = 0; i < q0.size(); ++i) error[i] = q0[i] - q[i];
}

void Posture::rows(std::size_t nv, const double* error, const double* v, double kp, double kv,
                   double* b) {
  for (std::size_t i = 0; i < nv; ++i) b[i] = kp * error[i] - kv * v[i];
}

}  // namespace wbc
