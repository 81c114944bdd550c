// The surface frame's pose and twist over time (wbc.sim.surface.Surface.state): a fixed pose,
// or a base pose moved by a tilt schedule (added to its URDF roll-pitch-yaw) and a translation
// schedule (added to its position).
#pragma once

#include "schedule.hpp"

namespace wbc {

// R = Rz(yaw) Ry(pitch) Rx(roll) (the URDF convention), row-major (3, 3), from [roll, pitch, yaw]
// [rad] (wbc.model.rpy.rotation_from_urdf_rpy).
void rotation_from_urdf_rpy(const double rpy[3], double R[9]);

// The world angular velocity [rad/s] of Rz(yaw) Ry(pitch) Rx(roll) whose angles [rad] change at
// rpy_rate [rad/s] (wbc.model.rpy.omega_world_from_urdf_rpy_rate).
void omega_world_from_urdf_rpy_rate(const double rpy[3], const double rpy_rate[3], double w[3]);

struct SurfaceMotion {
  double rpy[3] = {0, 0, 0};       // base orientation [rad]
  double position[3] = {0, 0, 0};  // base origin in world [m]
  double R_static[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};  // rotation of the base orientation
  Schedule tilt;         // (3,) [rad] added to rpy; empty: none
  Schedule translation;  // (3,) [m] added to position; empty: none

  bool is_static() const { return tilt.empty() && translation.empty(); }

  // Pose and twist at t [s]: R_surface_to_world (3, 3) row-major, p_surface_in_world [m],
  // v_surface_origin_world [m/s], w_surface_world [rad/s].
  void state(double t, double R[9], double p[3], double v[3], double w[3]) const;
};

}  // namespace wbc
