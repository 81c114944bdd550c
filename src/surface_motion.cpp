// The surface's motion (surface_motion.hpp); the expressions keep the operation order of
// wbc.model.rpy and wbc.sim.surface.
#include "surface_motion.hpp"

#include <cmath>

namespace wbc {

void rotation_from_urdf_rpy(const double rpy[3], double R[9]) {
  const double cr = std::cos(rpy[0]), sr = std::sin(rpy[0]);
  const double cp = std::cos(rpy[1]), sp = std::sin(rpy[1]);
  const double cy = std::cos(rpy[2]), sy = std::sin(rpy[2]);
  R[0] = cy * cp;
  R[1] = cy * sp * sr - sy * cr;
  R[2] = cy * sp * cr + sy * sr;
  R[3] = sy * cp;
  R[4] = sy * sp * sr + cy * cr;
  R[5] = sy * sp * cr - cy * sr;
  R[6] = -sp;
  R[7] = cp * sr;
  R[8] = cp * cr;
}

void omega_world_from_urdf_rpy_rate(const double rpy[3], const double rpy_rate[3], double w[3]) {
  const double cp = std::cos(rpy[1]), sp = std::sin(rpy[1]);
  const double cy = std::cos(rpy[2]), sy = std::sin(rpy[2]);
  const double dr = rpy_rate[0], dp = rpy_rate[1], dy = rpy_rate[2];
  w[0] = dr * cy * cp - dp * sy;
  w[1] = dr * sy * cp + dp * cy;
  w[2] = -dr * sp + dy;
}

void SurfaceMotion::state(double t, double R[9], double p[3], double v[3], double w[3]) const {
  if (tilt.empty()) {
    for (int k = 0; k < 9; ++k) R[k] = R_static[k];
    w[0] = w[1] = w[2] = 0.0;
  } else {
    double d_rpy[3], rate[3], now[3];
    tilt.value_and_rate(t, d_rpy, rate);
    for (int k = 0; k < 3; ++k) now[k] = rpy[k] + d_rpy[k];
    rotation_from_urdf_rpy(now, R);
    omega_world_from_urdf_rpy_rate(now, rate, w);
  }
  if (translation.empty()) {
    for (int k = 0; k < 3; ++k) {
      p[k] = position[k];
      v[k] = 0.0;
    }
  } else {
    double dp[3];
    translation.value_and_rate(t, dp, v);
    for (int k = 0; k < 3; ++k) p[k] = position[k] + dp[k];
  }
}

}  // namespace wbc
