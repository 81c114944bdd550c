// The per-point penalty contact law (see contact_law.hpp and wbc.sim.contact).
#include "contact_law.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace wbc::contact {
namespace {

constexpr double kPi = 3.141592653589793;  // math.pi

// Python's max(a, b): a unless b is strictly larger (so max(-0.0, 0.0) is -0.0, and a NaN in
// a is kept); min likewise.
inline double py_max(double a, double b) { return b > a ? b : a; }
inline double py_min(double a, double b) { return b < a ? b : a; }

// Raised-cosine window s(x) [-] and its derivative s'(x) [1/m], half length `half`, flank `flank`:
// s = 1/2 (1 + cos phi), phi = clip(pi (|x| - (half - flank)) / flank, 0, pi).
inline void window(double x, double half, double flank, double& s, double& ds) {
  const double scale = kPi / flank;
  const double phi = py_min(py_max((std::fabs(x) - (half - flank)) * scale, 0.0), kPi);
  s = 0.5 * (1.0 + std::cos(phi));
  ds = -0.5 * scale * std::copysign(std::sin(phi), x);
}

// Defect height h [m] and gradient (gx, gy) = (dh/dx, dh/dy) [-] at (x, y) (surface frame).
inline void height_and_gradient(double x, double y, const Table& defects, double& h, double& gx,
                                double& gy) {
  h = 0.0;
  gx = 0.0;
  gy = 0.0;
  for (std::size_t d = 0; d < defects.rows; ++d) {
    const double* row = defects.data + d * DEFECT_COLUMNS;
    const double c = row[D_COS];
    const double s = row[D_SIN];
    const double dx = x - row[D_CX];
    const double dy = y - row[D_CY];
    const double u = dx * c + dy * s;  // along the direction [m]
    const double w = dy * c - dx * s;  // across it [m]
    double s_u, ds_u, s_w, ds_w;
    window(u, row[D_HALF_L], row[D_FLANK], s_u, ds_u);
    window(w, row[D_HALF_W], row[D_FLANK], s_w, ds_w);
    const double a = row[D_AMP];
    double gu, gw;
    if (row[D_TILT] != 0.0) {  // g u s(u) s(w)
      h += a * u * s_u * s_w;
      gu = a * (s_u + u * ds_u) * s_w;
      gw = a * u * s_u * ds_w;
    } else {  // A s(u) s(w)
      h += a * s_u * s_w;
      gu = a * ds_u * s_w;
      gw = a * s_u * ds_w;
    }
    gx += c * gu - s * gw;  // (u, w) gradient back into the surface axes
    gy += s * gu + c * gw;
  }
}

// Stiffness [N/m] at (x, y): the last region holding the point, else k_base.
inline double stiffness(double x, double y, double k_base, const Table& regions) {
  double k = k_base;
  for (std::size_t r = 0; r < regions.rows; ++r) {
    const double* row = regions.data + r * REGION_COLUMNS;
    if (row[R_X0] <= x && x < row[R_X1] && row[R_Y0] <= y && y < row[R_Y1]) k = row[R_K];
  }
  return k;
}

// Depth [m] of a point xi = [x, y, z, ...] behind a box's nearest side face (0 if outside):
// centre (cx, cy) [m], yaw (c, s), half sizes hu, hw [m], height [m].
inline double box_depth(const double* xi, double cx, double cy, double c, double s, double hu,
                        double hw, double height) {
  if (!(xi[2] < height)) return 0.0;
  const double dx = xi[0] - cx;
  const double dy = xi[1] - cy;
  const double e = py_min(hu - std::fabs(dx * c + dy * s), hw - std::fabs(dy * c - dx * s));
  return e > 0.0 ? e : 0.0;
}

// NumPy's order of floats for sorting (NaN last): a < b, or b is NaN and a is not.
inline bool sort_less(double a, double b) { return a < b || (std::isnan(b) && !std::isnan(a)); }

}  // namespace

double sheet_deflection(const double* penetration, const double* weights, std::size_t n,
                        double k_local, double k_sheet) {
  // the points by decreasing penetration, ties in index order (np.argsort(-penetration,
  // kind="mergesort")); any order of ties gives one s
  std::vector<std::size_t> order(n);
  for (std::size_t i = 0; i < n; ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [penetration](std::size_t i, std::size_t j) {
    return sort_less(-penetration[i], -penetration[j]);
  });
  double sum_w = 0.0;
  double sum_wd = 0.0;
  double s = 0.0;
  for (std::size_t m = 0; m < n; ++m) {
    const std::size_t i = order[m];
    const double d = penetration[i];
    if (d <= s) break;  // this point, and every later one, is above the deflected sheet
    sum_w += weights[i];
    sum_wd += weights[i] * d;
    s = k_local * sum_wd / (k_sheet + k_local * sum_w);
  }
  return s;
}

void defects_height_and_gradient(const double* xy, std::size_t n, const Table& defects, double* h,
                                 double* grad) {
  for (std::size_t i = 0; i < n; ++i)
    height_and_gradient(xy[2 * i], xy[2 * i + 1], defects, h[i], grad[2 * i], grad[2 * i + 1]);
}

void regions_stiffness(const double* xy, std::size_t n, double k_base, const Table& regions,
                       double* k) {
  for (std::size_t i = 0; i < n; ++i) k[i] = stiffness(xy[2 * i], xy[2 * i + 1], k_base, regions);
}

StepTotals contact_step(const StepInputs& in, const StepOutputs& out) {
  const std::size_t n_all = in.n_all;
  const std::size_t n_face = in.n_face;
  const double* R_sw = in.R_sw;  // row-major: R_sw[3 * i + j] is R_sw[i, j]
  const double* R_tw = in.R_tw;
  const double* w_sw = in.w_sw;
  const double* weights = in.weights;
  double* X = out.X;  // row i at X + 6 i
  double* F = out.F;  // row i at F + 3 i
  double* pen = out.pen;

  // ---- tool state in the surface frame: origin o, relative velocity a and angular rate wr,
  // rotation tool -> surface R_ts (R_ws = R_sw^T; the surface point under the tool origin moves
  // with v_sw + w_sw x dp)
  double dp[3], vr[3], wd[3];
  for (int k = 0; k < 3; ++k) {
    dp[k] = in.p_tw[k] - in.p_sw[k];
    vr[k] = in.v_tw[k] - in.v_sw[k];
    wd[k] = in.w_tw[k] - w_sw[k];
  }
  vr[0] -= w_sw[1] * dp[2] - w_sw[2] * dp[1];
  vr[1] -= w_sw[2] * dp[0] - w_sw[0] * dp[2];
  vr[2] -= w_sw[0] * dp[1] - w_sw[1] * dp[0];
  double o[3], a[3], wr[3], R_ts[3][3];
  for (int i = 0; i < 3; ++i) {
    o[i] = R_sw[i] * dp[0] + R_sw[3 + i] * dp[1] + R_sw[6 + i] * dp[2];
    a[i] = R_sw[i] * vr[0] + R_sw[3 + i] * vr[1] + R_sw[6 + i] * vr[2];
    wr[i] = R_sw[i] * wd[0] + R_sw[3 + i] * wd[1] + R_sw[6 + i] * wd[2];
    for (int j = 0; j < 3; ++j)
      R_ts[i][j] = R_sw[i] * R_tw[j] + R_sw[3 + i] * R_tw[3 + j] + R_sw[6 + i] * R_tw[6 + j];
  }

  // ---- the points: x = o + R_ts P, xdot = a + wr x (R_ts P); the face's penetrations
  std::vector<double> P(3 * n_all);     // the points in the tool frame, row i at P + 3 i
  std::vector<double> grad(2 * n_face);  // the defect gradient under each face point
  for (std::size_t i = 0; i < n_all; ++i) {
    double* Pi = P.data() + 3 * i;
    if (i == 0 && in.ball_radius > 0.0) {  // the ball's lowest point along the surface normal
      for (int k = 0; k < 3; ++k) Pi[k] = in.ball_center[k] - in.ball_radius * R_ts[2][k];
    } else {
      for (int k = 0; k < 3; ++k) Pi[k] = in.points[3 * i + k];
    }
    const double q0 = R_ts[0][0] * Pi[0] + R_ts[0][1] * Pi[1] + R_ts[0][2] * Pi[2];  // R_ts P
    const double q1 = R_ts[1][0] * Pi[0] + R_ts[1][1] * Pi[1] + R_ts[1][2] * Pi[2];
    const double q2 = R_ts[2][0] * Pi[0] + R_ts[2][1] * Pi[1] + R_ts[2][2] * Pi[2];
    double* Xi = X + 6 * i;
    Xi[0] = o[0] + q0;
    Xi[1] = o[1] + q1;
    Xi[2] = o[2] + q2;
    Xi[3] = a[0] + (wr[1] * q2 - wr[2] * q1);
    Xi[4] = a[1] + (wr[2] * q0 - wr[0] * q2);
    Xi[5] = a[2] + (wr[0] * q1 - wr[1] * q0);
    F[3 * i] = F[3 * i + 1] = F[3 * i + 2] = 0.0;
    if (i < n_face) {
      double h = 0.0;
      grad[2 * i] = grad[2 * i + 1] = 0.0;
      if (in.defects.rows > 0)
        height_and_gradient(Xi[0], Xi[1], in.defects, h, grad[2 * i], grad[2 * i + 1]);
      pen[i] = h - Xi[2];  // the penetration delta_i [m]
    }
  }
  double energy = 0.0;
  if (in.k_sheet > 0.0) {  // on a sheet: the layer's penetration, below the deflected sheet
    const double s_sheet = sheet_deflection(pen, weights, n_face, in.k_base, in.k_sheet);
    for (std::size_t i = 0; i < n_face; ++i) pen[i] -= s_sheet;
    energy += in.k_sheet * s_sheet * s_sheet;  // times 1/2 below
  }

  // ---- face points: normal force along (-h_x, -h_y, 1), regularised Coulomb friction;
  // S = sum P F^T
  double S[3][3] = {{0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {0.0, 0.0, 0.0}};
  double f_sum[3] = {0.0, 0.0, 0.0};
  double force_normal = 0.0;
  for (std::size_t i = 0; i < n_face; ++i) {
    const double* Xi = X + 6 * i;
    const double x = Xi[0], y = Xi[1];
    const double xd = Xi[3], yd = Xi[4], zd = Xi[5];
    const double gx = grad[2 * i], gy = grad[2 * i + 1];
    const double delta = pen[i];
    const double kw = stiffness(x, y, in.k_base, in.regions) * weights[i];
    const double k_pen = kw * py_max(delta, 0.0);
    energy += k_pen * py_max(delta, 0.0);  // times 1/2 below
    double fn = 0.0;
    if (delta > 0.0)  // damping with delta_dot = grad h . xdot_xy - zdot, never pulling
      fn = py_max(in.damping * weights[i] * ((gx * xd + gy * yd) - zd) + k_pen, 0.0);
    force_normal += fn;
    const double c = fn * -in.mu / std::sqrt(xd * xd + yd * yd + in.v_eps * in.v_eps);
    out.coef[i] = c;
    double* Fi = F + 3 * i;
    Fi[0] = c * xd - fn * gx;
    Fi[1] = c * yd - fn * gy;
    Fi[2] = fn;
    const double* Pi = P.data() + 3 * i;
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j) S[k][j] += Pi[k] * Fi[j];
  }
  energy *= 0.5;

  // ---- obstacles: side points inside a box (below its top) pushed out of its nearest side face
  int n_touched = 0;
  const double ox = o[0], oy = o[1], oz = o[2];
  for (std::size_t j = 0; j < in.obstacles.rows; ++j) {
    const double* ob = in.obstacles.data + j * OBSTACLE_COLUMNS;
    out.touched[j] = false;
    if (ob[O_ON] == 0.0 || oz - in.side_reach >= ob[O_HEIGHT]) continue;
    const double cx = ob[O_CX], cy = ob[O_CY], c = ob[O_COS], s = ob[O_SIN];
    if (std::hypot(ox - cx, oy - cy) >= ob[O_RADIUS] + in.side_reach)
      continue;  // no side point can reach the box
    double e_obs = 0.0;  // elastic energy: depth e_i behind the nearest face, times k_o w_i
    for (std::size_t i = n_face; i < n_all; ++i) {
      const double e =
          box_depth(X + 6 * i, cx, cy, c, s, ob[O_HALF_U], ob[O_HALF_W], ob[O_HEIGHT]);
      e_obs += e * (ob[O_K] * weights[i]) * e;
    }
    if (e_obs == 0.0) continue;
    out.touched[j] = true;
    ++n_touched;
    energy += 0.5 * e_obs;
    for (std::size_t i = n_face; i < n_all; ++i) {
      const double* xi = X + 6 * i;
      const double e = box_depth(xi, cx, cy, c, s, ob[O_HALF_U], ob[O_HALF_W], ob[O_HEIGHT]);
      if (e <= 0.0) continue;
      // outward normal of the nearest face, box axes (+-1, 0) or (0, +-1); (0, 0) on a
      // diagonal, where two faces are equally near
      const double dx = xi[0] - cx;
      const double dy = xi[1] - cy;
      const double u = dx * c + dy * s;
      const double w = dy * c - dx * s;
      const double d_u = ob[O_HALF_U] - std::fabs(u);
      const double d_w = ob[O_HALF_W] - std::fabs(w);
      const double n_u = std::copysign(d_u < d_w ? 1.0 : 0.0, u);
      const double n_w = std::copysign(d_w < d_u ? 1.0 : 0.0, w);
      const double nx = c * n_u - s * n_w;  // surface axes
      const double ny = s * n_u + c * n_w;
      const double e_rate = -(nx * (xi[3] - ob[O_VX]) + ny * (xi[4] - ob[O_VY]));
      const double f = py_max(e * (ob[O_K] * weights[i]) + e_rate * (ob[O_D] * weights[i]), 0.0);
      F[3 * i] += nx * f;
      F[3 * i + 1] += ny * f;
    }
  }
  for (std::size_t i = n_face; i < n_all; ++i) {  // the side points' share of S (in-plane forces)
    const double* Pi = P.data() + 3 * i;
    for (int k = 0; k < 3; ++k) {
      S[k][0] += Pi[k] * F[3 * i];
      S[k][1] += Pi[k] * F[3 * i + 1];
    }
  }

  // ---- wrench about the tool origin: forces into tool axes (R_ts^T), tau = sum P x F_tool
  for (std::size_t i = 0; i < n_all; ++i)
    for (int k = 0; k < 3; ++k) f_sum[k] += F[3 * i + k];
  double T[3][3];  // S R_ts: sum P F_tool^T
  double* wt = out.wrench_tool;
  for (int k = 0; k < 3; ++k) {
    for (int j = 0; j < 3; ++j)
      T[k][j] = S[k][0] * R_ts[0][j] + S[k][1] * R_ts[1][j] + S[k][2] * R_ts[2][j];
    wt[k] = f_sum[0] * R_ts[0][k] + f_sum[1] * R_ts[1][k] + f_sum[2] * R_ts[2][k];
  }
  wt[3] = T[1][2] - T[2][1];
  wt[4] = T[2][0] - T[0][2];
  wt[5] = T[0][1] - T[1][0];
  for (int k = 0; k < 3; ++k)
    for (int b : {0, 3})
      out.wrench_world[b + k] =
          R_tw[3 * k] * wt[b] + R_tw[3 * k + 1] * wt[b + 1] + R_tw[3 * k + 2] * wt[b + 2];
  return {energy, force_normal, n_touched};
}

}  // namespace wbc::contact
