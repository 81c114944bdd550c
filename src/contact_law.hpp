// The per-point penalty contact law of wbc.sim.contact, compiled: one call per plant step,
// writing into buffers the caller owns.
//
// The law, the frames and the sign conventions are stated in the docstring of wbc.sim.contact;
// the tables are described in wbc.sim.contact_kernel (which packs them). Summary:
//
// * Surface frame s: Z along the outward normal. Tool frame: Z out of the tool face. World: Z up.
//   SI units: [m], [s], [N], [N m], [rad].
// * Penetration of a face point, delta_i = h(x_i, y_i) - z_i (> 0 in contact), h the defect profile.
// * Normal force f_n,i = max(0, k_i delta_i + d_i delta_dot_i) if delta_i > 0, else 0, along
//   (-h_x, -h_y, 1); delta_dot_i = grad h . xdot_xy - zdot (Gierlak (A17) normal term and damping).
// * Regularised Coulomb friction f_t,i = -mu f_n,i v_t,i / sqrt(|v_t,i|^2 + v_eps^2)
//   (Gierlak (A17) tangential terms).
// * On a sheet (k_sheet > 0, wbc.sim.sheet): delta_i is measured below the deflected sheet s and
//   the elastic energy holds 1/2 K_s s^2.
// * Obstacles: a side point inside a box (below its top) is pushed out of the nearest side face
//   with max(0, k_o w_j e_j + d_o w_j e_dot_j), e_j its depth behind that face.
// * The wrench [F; tau] is the one the environment exerts on the tool, about the tool origin.
//
// Every expression keeps the operation order of the numba kernel it replaces (no FMA contraction,
// no reassociation: built with -ffp-contract=off and without -ffast-math), so the same inputs give
// the same bits as that kernel did. Python's max(a, b) / min(a, b) are py_max / py_min below (they
// return a unless b is strictly larger / smaller), not std::max / std::min.
#pragma once

#include <cstddef>

namespace wbc::contact {

// Defect table columns, one row per defect (n_defects, 9): tilt flag (1 for a tilted patch, 0 for
// a depression or bump), centre x, y [m], cos, sin of the direction, half length, half width,
// flank [m], amplitude [m] (signed height of a depression or bump) or slope [m/m] (a tilt).
enum DefectColumn : std::size_t {
  D_TILT, D_CX, D_CY, D_COS, D_SIN, D_HALF_L, D_HALF_W, D_FLANK, D_AMP, DEFECT_COLUMNS
};

// Stiffness region table columns (n_regions, 5): x_min, x_max, y_min, y_max [m], stiffness [N/m].
enum RegionColumn : std::size_t { R_X0, R_X1, R_Y0, R_Y1, R_K, REGION_COLUMNS };

// Obstacle table columns (n_obstacles, 13): present flag, centre x, y [m] and its rate [m/s] at
// this step (the per-step columns, filled by the caller), cos, sin of the yaw, half sizes [m],
// height [m], stiffness [N/m], damping [N s/m], footprint bounding radius [m].
enum ObstacleColumn : std::size_t {
  O_ON, O_CX, O_CY, O_VX, O_VY,
  O_COS, O_SIN, O_HALF_U, O_HALF_W, O_HEIGHT, O_K, O_D, O_RADIUS, OBSTACLE_COLUMNS
};

// A row-major table of `rows` rows; the number of columns is fixed by its kind (above).
struct Table {
  const double* data = nullptr;
  std::size_t rows = 0;
};

// The inputs of one contact step. Matrices are row-major 3x3, vectors have 3 entries.
struct StepInputs {
  const double* R_tw;         // tool orientation in world (3, 3)
  const double* p_tw;         // tool origin in world (3,) [m]
  const double* v_tw;         // linear velocity of the tool origin, world (3,) [m/s]
  const double* w_tw;         // angular velocity of the tool, world axes (3,) [rad/s]
  const double* R_sw;         // surface orientation in world (3, 3)
  const double* p_sw;         // surface origin in world (3,) [m]
  const double* v_sw;         // linear velocity of the surface origin, world (3,) [m/s]
  const double* w_sw;         // angular velocity of the surface, world axes (3,) [rad/s]
  const double* points;       // tool points (N + M, 3) in the tool frame, face rows first [m]
  const double* weights;      // their weights (N + M,) [-]
  std::size_t n_all;          // N + M
  std::size_t n_face;         // N
  const double* ball_center;  // ball centre in the tool frame (3,) [m] (ball tool)
  double ball_radius;  // [m]; > 0: face point 0 is the ball's lowest point along the surface
                       // normal; 0 keeps points[0] (flat tool)
  double k_base;       // surface stiffness outside the regions at this step [N/m]; on a sheet,
                       // the local layer's k_l
  double k_sheet;      // the sheet's spring K_s [N/m] (wbc.sim.sheet); 0: no sheet
  double damping;      // surface damping D_e [N s/m]
  double mu;           // Coulomb friction coefficient [-]
  double v_eps;        // friction regularisation velocity [m/s]
  Table defects;       // defect table
  Table regions;       // stiffness region table
  Table obstacles;     // obstacle table, its per-step columns at this step
  double side_reach;   // largest distance of a side point from the tool origin [m]
};

// The outputs of one contact step, written in place.
struct StepOutputs {
  double* X;             // (N + M, 6): points [x, y, z, xdot, ydot, zdot] in the surface frame,
                         // velocity relative to the surface material [m], [m/s]
  double* F;             // (N + M, 3): force on the tool at each point, surface axes [N]
  double* pen;           // (N,): signed penetration of the face points [m] (on a sheet, below
                         // the deflected sheet)
  double* coef;          // (N,): friction coefficient -mu f_n / sqrt(|v_t|^2 + v_eps^2) [N s/m]
                         // (the friction force is coef * v_t)
  double* wrench_tool;   // (6,): [F; tau] about the tool origin, tool axes [N], [N m]
  double* wrench_world;  // (6,): the same in world axes
  bool* touched;         // (n_obstacles,): whether each obstacle pushes a side point
};

// What contact_step returns besides its buffers.
struct StepTotals {
  double elastic_energy;  // [J]
  double force_normal;    // total normal force over the face points [N], >= 0
  int n_touched;          // number of obstacles touched
};

// Contact forces on the tool's N face and M side points, and their wrench (see the top of this
// file and wbc.sim.contact).
StepTotals contact_step(const StepInputs& in, const StepOutputs& out);

// Fill h (n,) [m] and grad (n, 2) [-] with the defect height and its gradient (dh/dx, dh/dy) at
// the points xy (n, 2) [m] of the surface frame. A defect's height is h = A s_L(u) s_W(w)
// (depression, bump) or h = g u s_L(u) s_W(w) (tilt), with the raised-cosine windows
// s = 1/2 (1 + cos phi), phi = clip(pi (|x| - (L/2 - f)) / f, 0, pi), (u, w) the point's
// coordinates along and across the defect's direction from its centre; defects add up.
void defects_height_and_gradient(const double* xy, std::size_t n, const Table& defects, double* h,
                                 double* grad);

// Fill k (n,) [N/m] with the stiffness at the points xy (n, 2) [m]: the last region holding the
// point (x_min <= x < x_max and y_min <= y < y_max), else k_base.
void regions_stiffness(const double* xy, std::size_t n, double k_base, const Table& regions,
                       double* k);

// The sheet's deflection s [m] that balances the n face points pressing it (wbc.sim.sheet):
// s >= 0 with K_s s = k_l sum_i w_i max(0, delta_i - s), 0 when no point is below the surface.
//   penetration: delta_i of each face point below the undeflected surface (n,) [m] (> 0: below)
//   weights: the points' area weights w_i (n,) [-], positive
//   k_local: the local layer's stiffness k_l [N/m] (point i: k_l w_i)
//   k_sheet: the sheet's support stiffness K_s [N/m]
// With the penetrations in decreasing order (a stable order: ties keep their index order), the
// points in contact are the first m, for the smallest m whose root
// s_m = k_l sum_{j <= m} w_j delta_j / (K_s + k_l sum_{j <= m} w_j) leaves the next point out of
// contact (s_m >= delta_{m+1}).
double sheet_deflection(const double* penetration, const double* weights, std::size_t n,
                        double k_local, double k_sheet);

}  // namespace wbc::contact
