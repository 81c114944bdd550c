// Solanes' roll-pitch-yaw angles (R = Rx(roll) Ry(pitch) Rz(yaw), wbc.model.rpy): the matrix E of
// eq. (4) that maps the angle rates to the angular velocity in world, and its time derivative,
// for the snapshot (src/snapshot.cpp) and the tasks that need them.
#pragma once

#include <cmath>

namespace wbc {

// E(roll, pitch) of Solanes eq. (4), omega_world = E rho' (wbc.model.rpy.rates_matrix), row-major.
inline void rates_matrix(double roll, double pitch, double E[9]) {
  const double ca = std::cos(roll), sa = std::sin(roll);
  const double cb = std::cos(pitch), sb = std::sin(pitch);
  const double values[9] = {1.0, 0.0, sb,        //
                            0.0, ca,  -sa * cb,  //
                            0.0, sa,  ca * cb};
  for (int k = 0; k < 9; ++k) E[k] = values[k];
}

// E' from the cosines and sines of roll (ca, sa) and pitch (cb, sb) and the rates roll_rate,
// pitch_rate [rad/s], row-major: for a caller that has them already (the snapshot).
inline void rates_matrix_dot(double ca, double sa, double cb, double sb, double roll_rate,
                             double pitch_rate, double E_dot[9]) {
  const double da = roll_rate, db = pitch_rate;
  const double values[9] = {0.0, 0.0,      cb * db,                       //
                            0.0, -sa * da, -ca * cb * da + sa * sb * db,  //
                            0.0, ca * da,  -sa * cb * da - ca * sb * db};
  for (int k = 0; k < 9; ++k) E_dot[k] = values[k];
}

// E' at the angles roll, pitch [rad] and their rates roll_rate, pitch_rate [rad/s]
// (wbc.model.rpy.rates_matrix_dot), row-major.
inline void rates_matrix_dot(double roll, double pitch, double roll_rate, double pitch_rate,
                             double E_dot[9]) {
  rates_matrix_dot(std::cos(roll), std::sin(roll), std::cos(pitch), std::sin(pitch), roll_rate,
                   pitch_rate, E_dot);
}

}  // namespace wbc
