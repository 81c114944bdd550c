// The contact's scene (wbc.sim.contact.ContactModel): the tool's points, the surface with its
// motion, stiffness schedule, defects and regions, and the obstacles with their schedules; and
// its evaluation at one instant, which gathers the per-step inputs of the contact law
// (contact_law.hpp) and calls it.
#pragma once

#include <cstddef>
#include <vector>

#include "schedule.hpp"
#include "surface_motion.hpp"

namespace wbc {

// An obstacle whose presence or centre changes with time: a row of the obstacle table whose
// per-step columns are written at every step (wbc.sim.obstacle.Obstacle).
struct TimedObstacle {
  std::size_t row = 0;
  double appear_at = 0.0;     // [s]; NaN: present from the start
  double disappear_at = 0.0;  // [s]; NaN: never leaves
  Schedule center;            // (2,) [m] in the surface frame; empty: the table's fixed centre
};

// Everything the contact law needs besides the tool's state (wbc.sim.contact.ContactModel); the
// tables are those of wbc.sim.contact_kernel, row-major.
struct ContactScene {
  std::vector<double> points;   // (N + M, 3) tool points, face rows first [m]
  std::vector<double> weights;  // (N + M,) [-]
  std::size_t n_face = 0;       // N
  double ball_center[3] = {0, 0, 0};
  double ball_radius = 0.0;  // [m]; 0: flat tool
  double side_reach = 0.0;   // [m]
  double k_base = 0.0;       // [N/m] outside the regions (on a sheet: k_l)
  Schedule k_schedule;       // scalar [N/m]; when given, replaces k_base
  double k_sheet = 0.0;      // [N/m]; 0: no sheet
  double damping = 0.0;      // [N s/m]
  double mu = 0.0;           // [-]
  double v_eps = 0.0;        // [m/s]
  std::vector<double> defects, regions, obstacles;  // tables (rows, 9), (rows, 5), (rows, 13)
  std::vector<TimedObstacle> timed;
  SurfaceMotion surface;
};

// The contact at the current state. A contact model written in Python fills wrench_tool and
// force_normal only.
struct ContactState {
  bool evaluated = false;  // false before the first evaluation (no load)
  std::vector<double> X, F, pen, coef;  // the law's per-point outputs (contact_law.hpp)
  std::vector<unsigned char> touched;   // one per obstacle
  double wrench_tool[6] = {0, 0, 0, 0, 0, 0};   // [N, N m], tool axes
  double wrench_world[6] = {0, 0, 0, 0, 0, 0};  // [N, N m], world axes
  double elastic_energy = 0.0;                  // [J]
  double force_normal = 0.0;                    // [N]
  int n_touched = 0;
  double R_sw[9], p_sw[3];    // the surface's pose at this state
  double R_tool[9], p_tool[3];  // the tool's pose (row-major (3, 3), [m])
};

// The surface pose, stiffness and obstacles at t [s], and the contact law's forces on the tool
// at pose (R_tool row-major (3, 3), p_tool [m]) moving at v_tool (origin, world) [m/s] and
// w_tool (world axes) [rad/s]. The scene's obstacle table holds the per-step columns at t after
// the call. `cs` must have been sized by size_state().
void evaluate_scene(ContactScene& scene, double t, const double* R_tool, const double* p_tool,
                    const double* v_tool, const double* w_tool, ContactState& cs);

// Size the per-point buffers of `cs` for `scene` (and check the scene's shapes).
void size_state(const ContactScene& scene, ContactState& cs);

}  // namespace wbc
