// Gierlak's cooperative force law and its parameter adaptation (gierlak_tasks.hpp): the law's
// operations in the order of the NumPy law they replace, and the regressors (23)-(24) written
// out from the model (A1)-(A10).
#include "gierlak_tasks.hpp"

#include <cmath>
#include <stdexcept>

namespace wbc {

namespace {

constexpr double PI = 3.141592653589793;

// Columns of p8..p10 and p11..p13 in p_tau (A28) and of p9, p10 and p12, p13 in p_n (A29).
constexpr std::size_t TAU_VISCOUS = 13, TAU_COULOMB = 16;
constexpr std::size_t N_VISCOUS = 9, N_COULOMB = 11;

// Inverse of a 3x3 matrix (row-major) by cofactors.
void inverse3(const double* a, double* out) {
  const double a00 = a[0], a01 = a[1], a02 = a[2];
  const double a10 = a[3], a11 = a[4], a12 = a[5];
  const double a20 = a[6], a21 = a[7], a22 = a[8];
  const double c00 = a11 * a22 - a12 * a21, c01 = a12 * a20 - a10 * a22,
               c02 = a10 * a21 - a11 * a20;
  const double det = a00 * c00 + a01 * c01 + a02 * c02;
  if (det == 0.0)
    throw std::domain_error("singular configuration: the Jacobian (A3) is not invertible");
  const double k = 1.0 / det;
  out[0] = c00 * k;
  out[1] = (a02 * a21 - a01 * a22) * k;
  out[2] = (a01 * a12 - a02 * a11) * k;
  out[3] = c01 * k;
  out[4] = (a00 * a22 - a02 * a20) * k;
  out[5] = (a02 * a10 - a00 * a12) * k;
  out[6] = c02 * k;
  out[7] = (a01 * a20 - a00 * a21) * k;
  out[8] = (a00 * a11 - a01 * a10) * k;
}

}  // namespace

void gierlak_regressors(const double* q, const double* qd, const double* v, const double* vd,
                        const double* geometry, double smoothing, double* y_tau, double* y_n) {
  const double l1 = geometry[0], l2 = geometry[1], l3 = geometry[2], grav = geometry[3];
  const double s1 = std::sin(q[0]), c1 = std::cos(q[0]);
  const double s2 = std::sin(q[1]), c2 = std::cos(q[1]);
  const double s3 = std::sin(q[2]), c3 = std::cos(q[2]);
  // Point D's Jacobian (A3) with z up (the constant height does not matter) and its rate.
  const double reach = l1 + l2 * c2 + l3 * c3;
  const double reach_dot = -l2 * s2 * qd[1] - l3 * s3 * qd[2];
  const double J[9] = {-reach * s1, -l2 * s2 * c1, -l3 * s3 * c1,
                       reach * c1,  -l2 * s2 * s1, -l3 * s3 * s1,
                       0.0,         l2 * c2,       l3 * c3};
  const double J_dot[9] = {-reach_dot * s1 - reach * c1 * qd[0],
                           -l2 * (c2 * qd[1] * c1 - s2 * s1 * qd[0]),
                           -l3 * (c3 * qd[2] * c1 - s3 * s1 * qd[0]),
                           reach_dot * c1 - reach * s1 * qd[0],
                           -l2 * (c2 * qd[1] * s1 + s2 * c1 * qd[0]),
                           -l3 * (c3 * qd[2] * s1 + s3 * c1 * qd[0]),
                           0.0,
                           -l2 * s2 * qd[1],
                           -l3 * s3 * qd[2]};
  double J_inv[9];
  inverse3(J, J_inv);
  // f = J^-T (M a + C w + F + G) with w = J^-1 E v, a = J^-1 (E v' - J' w) (A1); f is linear
  // in p1..p13 and affine in P_e: E = diag(1, 1, 0) gives the plain coefficients, the part
  // E = diag(0, 0, 1) those of p_i P_e. phi[k] is the joint-space coefficient of p_{k+1}.
  const double cos_2q2 = std::cos(2 * q[1]), sin_2q2 = std::sin(2 * q[1]);
  const double cos_2q3 = std::cos(2 * q[2]), sin_2q3 = std::sin(2 * q[2]);
  const double cos_32 = std::cos(q[2] - q[1]), sin_32 = std::sin(q[2] - q[1]);
  const double vs = smoothing;
  double sw[3];
  for (int i = 0; i < 3; ++i)
    sw[i] = vs > 0.0 ? std::tanh(qd[i] / vs) : (qd[i] > 0.0) - (qd[i] < 0.0);  // Remark 1
  double y[2][3][13];  // [plain, compliance][row x y z][p1..p13]
  for (int part = 0; part < 2; ++part) {
    const double ev[3] = {part ? 0.0 : v[0], part ? 0.0 : v[1], part ? v[2] : 0.0};
    const double evd[3] = {part ? 0.0 : vd[0], part ? 0.0 : vd[1], part ? vd[2] : 0.0};
    double w[3], rhs[3], a[3];
    for (int i = 0; i < 3; ++i)
      w[i] = J_inv[3 * i] * ev[0] + J_inv[3 * i + 1] * ev[1] + J_inv[3 * i + 2] * ev[2];
    for (int i = 0; i < 3; ++i)
      rhs[i] = evd[i] - (J_dot[3 * i] * w[0] + J_dot[3 * i + 1] * w[1] + J_dot[3 * i + 2] * w[2]);
    for (int i = 0; i < 3; ++i)
      a[i] = J_inv[3 * i] * rhs[0] + J_inv[3 * i + 1] * rhs[1] + J_inv[3 * i + 2] * rhs[2];
    // coefficient vectors of the entries of M (A4)-(A5) and C (A6)-(A8)
    const double m11[3] = {a[0], 0.0, 0.0}, m23[3] = {0.0, a[2], a[1]};
    const double cb[3] = {-(qd[1] * w[0] + qd[0] * w[1]), qd[0] * w[0], 0.0};
    const double cc[3] = {-(qd[2] * w[0] + qd[0] * w[2]), 0.0, qd[0] * w[0]};
    const double ck[3] = {0.0, -qd[2] * w[2], qd[1] * w[1]};
    double phi[13][3] = {};
    for (int i = 0; i < 3; ++i) {
      phi[0][i] = 2 * l1 * c2 * m11[i] + l1 * s2 * cb[i];
      phi[1][i] = 2 * (l1 + l2 * c2) * c3 * m11[i] + l2 * cos_32 * m23[i] + l2 * s2 * c3 * cb[i] +
                  (l1 + l2 * c2) * s3 * cc[i] + l2 * sin_32 * ck[i];
      phi[2][i] = 0.5 * cos_2q2 * m11[i] + 0.5 * sin_2q2 * cb[i];
      phi[3][i] = 0.5 * cos_2q3 * m11[i] + 0.5 * sin_2q3 * cc[i];
      phi[4][i] = m11[i];
    }
    phi[5][1] = a[1];
    phi[6][2] = a[2];
    if (part == 0) {
      phi[0][1] += grav * c2;  // G (A10)
      phi[1][2] += grav * c3;
      for (int i = 0; i < 3; ++i) {  // F (A9)
        phi[7 + i][i] = qd[i];
        phi[10 + i][i] = sw[i];
      }
    }
    for (int r = 0; r < 3; ++r)  // J^-T phi
      for (int k = 0; k < 13; ++k)
        y[part][r][k] = J_inv[r] * phi[k][0] + J_inv[3 + r] * phi[k][1] + J_inv[6 + r] * phi[k][2];
  }
  // the columns of p_tau (A28) and p_n (A29): (base parameter, times P_e)
  static const int TAU[GIERLAK_TAU_PARAMETERS][2] = {
      {1, 0}, {1, 1}, {2, 0}, {2, 1}, {3, 0}, {3, 1}, {4, 0}, {4, 1}, {5, 0}, {6, 0},
      {6, 1}, {7, 0}, {7, 1}, {8, 0}, {9, 0}, {10, 0}, {11, 0}, {12, 0}, {13, 0}};
  static const int N[GIERLAK_N_PARAMETERS][2] = {{1, 0}, {2, 0}, {2, 1}, {3, 0}, {4, 0},
                                                 {6, 0}, {6, 1}, {7, 0}, {7, 1}, {9, 0},
                                                 {10, 0}, {12, 0}, {13, 0}};
  for (std::size_t k = 0; k < GIERLAK_TAU_PARAMETERS; ++k)
    for (int r = 0; r < 2; ++r) y_tau[2 * k + r] = y[TAU[k][1]][r][TAU[k][0] - 1];
  for (std::size_t k = 0; k < GIERLAK_N_PARAMETERS; ++k) y_n[k] = y[N[k][1]][2][N[k][0] - 1];
}

StateVariableFilter::StateVariableFilter(double cutoff_hz, double dt) {
  const double w = 2.0 * PI * cutoff_hz;
  const double e = std::exp(-w * dt);
  ad = {(1.0 + w * dt) * e, dt * e, -w * w * dt * e, (1.0 - w * dt) * e};
  bd = {1.0 - (1.0 + w * dt) * e, w * w * dt * e};
}

void StateVariableFilter::reset() {
  x = {0.0, 0.0};
  started = false;
}

void StateVariableFilter::step(double u) {
  if (!started) {
    x = {u, 0.0};
    started = true;
    return;
  }
  const double y = ad[0] * x[0] + ad[1] * x[1] + bd[0] * u;
  const double y_rate = ad[2] * x[0] + ad[3] * x[1] + bd[1] * u;
  x = {y, y_rate};
}

CooperativeForce::CooperativeForce(const CooperativeForceGains& gains, double dt,
                                   double force_filter_hz, double acceleration_filter_hz,
                                   const double* p_tau0, const double* p_n0)
    : g(gains), force_filter(force_filter_hz, dt), accel_filter(acceleration_filter_hz, dt) {
  for (std::size_t k = 0; k < GIERLAK_TAU_PARAMETERS; ++k) p_hat_tau0[k] = p_tau0[k];
  for (std::size_t k = 0; k < GIERLAK_N_PARAMETERS; ++k) p_hat_n0[k] = p_n0[k];
  for (double* a : {q, qd, v_pin, c, c_dot, lam, force_ref, delta, s, v, v_dot, v_xyz,
                    v_dot_xyz, u_pd, u_comp, u_force, u_robust, torque, error})
    for (int i = 0; i < 3; ++i) a[i] = 0.0;
  for (double& x : jacobian) x = 0.0;
  for (double& x : y_tau) x = 0.0;
  for (double& x : y_n) x = 0.0;
  force[0] = force[1] = 0.0;
  e_tau[0] = e_tau[1] = e_tau_dot[0] = e_tau_dot[1] = 0.0;
  reset();
}

void CooperativeForce::reset() {
  force_filter.reset();
  accel_filter.reset();
  for (std::size_t k = 0; k < GIERLAK_TAU_PARAMETERS; ++k) p_hat_tau[k] = p_hat_tau0[k];
  for (std::size_t k = 0; k < GIERLAK_N_PARAMETERS; ++k) p_hat_n[k] = p_hat_n0[k];
}

void CooperativeForce::kinematics(const double* qp, double* c_out, double* J) const {
  const double s1 = std::sin(qp[0]), c1 = std::cos(qp[0]);
  const double s2 = std::sin(qp[1]), c2 = std::cos(qp[1]);
  const double s3 = std::sin(qp[2]), c3 = std::cos(qp[2]);
  const double reach = g.l1 + g.l2 * c2 + g.l3 * c3;
  c_out[0] = reach * c1;
  c_out[1] = reach * s1;
  c_out[2] = -(g.d1 + g.l2 * s2 + g.l3 * s3 - g.d5);  // (A2), rows (x, y, -z)
  const double a2 = g.l2 * s2, a3 = g.l3 * s3;
  const double rows[9] = {-reach * s1, -a2 * c1,    -a3 * c1,     // (A3)
                          reach * c1,  -a2 * s1,    -a3 * s1,
                          0.0,         -g.l2 * c2,  -g.l3 * c3};
  for (int k = 0; k < 9; ++k) J[k] = rows[k];
}

void CooperativeForce::measure(const double* q_pin, const double* v_pin_in,
                               const double* rotation, const double* wrench, const double* ref,
                               const double* ref_d, const double* ref_dd, double f_end,
                               double f_end_d, double f_end_dd, double w_delta) {
  q[0] = q_pin[0], q[1] = q_pin[1], q[2] = q_pin[1] + q_pin[2];  // q = T q_pin
  qd[0] = v_pin_in[0], qd[1] = v_pin_in[1], qd[2] = v_pin_in[1] + v_pin_in[2];
  for (int i = 0; i < 3; ++i) v_pin[i] = v_pin_in[i];
  kinematics(q, c, jacobian);  // (A2)-(A3), task axes
  for (int r = 0; r < 3; ++r)
    c_dot[r] = jacobian[3 * r] * qd[0] + jacobian[3 * r + 1] * qd[1] + jacobian[3 * r + 2] * qd[2];
  double force_world[3];
  for (int r = 0; r < 3; ++r)
    force_world[r] = rotation[3 * r] * wrench[0] + rotation[3 * r + 1] * wrench[1] +
                     rotation[3 * r + 2] * wrench[2];
  lam[0] = force_world[0], lam[1] = force_world[1], lam[2] = -force_world[2];  // (2)
  const double f_en = -lam[2];
  force_filter.step(f_en);
  accel_filter.step(c_dot[2]);
  const double f_en_dot = force_filter.x[1], c_n_ddot = accel_filter.x[1];
  force[0] = f_en, force[1] = f_en_dot;
  force_ref[0] = f_end, force_ref[1] = f_end_d, force_ref[2] = f_end_dd;
  for (int i = 0; i < 2; ++i) {
    e_tau[i] = ref[i] - c[i];  // (5)
    e_tau_dot[i] = ref_d[i] - c_dot[i];
  }
  const double k_e = g.stiffness;
  delta[0] = c[2] + ref[2] - f_end / k_e;  // (7): c_n_nom = -w in these axes
  delta[1] = c_dot[2] + ref_d[2] - f_end_d / k_e;
  delta[2] = c_n_ddot + ref_dd[2] - f_end_dd / k_e;
  const double e_f = f_end - f_en;  // (6)
  const double e_f_dot = f_end_d - f_en_dot;
  const double w = w_delta, lam_n = g.lambda_n;
  for (int i = 0; i < 2; ++i) {
    s[i] = e_tau_dot[i] + g.lambda_tau[i] * e_tau[i];    // (9)
    v[i] = ref_d[i] + g.lambda_tau[i] * e_tau[i];        // (14), tangential
    v_dot[i] = ref_dd[i] + g.lambda_tau[i] * e_tau_dot[i];
  }
  s[2] = e_f_dot - w * delta[1] + lam_n * (e_f - w * delta[0]);      // (10)
  v[2] = f_end_d - w * delta[1] + lam_n * (e_f - w * delta[0]);      // (14), normal
  v_dot[2] = f_end_dd - w * delta[2] + lam_n * (e_f_dot - w * delta[1]);
  for (int i = 0; i < 3; ++i) {  // S = diag(1, 1, -1)
    v_xyz[i] = i == 2 ? -v[i] : v[i];
    v_dot_xyz[i] = i == 2 ? -v_dot[i] : v_dot[i];
  }
  const double geometry[4] = {g.l1, g.l2, g.l3, g.gravity};
  gierlak_regressors(q, qd, v_xyz, v_dot_xyz, geometry, g.coulomb_smoothing, y_tau, y_n);
  finish_regressors();
}

void CooperativeForce::finish_regressors() {
  for (double& y : y_n) y = -y;  // f_c = S f_xyz: the normal row changes sign
  if (!g.joint_friction) return;
  // F_pin = diag(p8..p10) v_pin + diag(p11..p13) tanh(v_pin / v_s); its task-space force is
  // J^-T T^-T F_pin, so the columns of p8..p13 become J^-T T^-T e_i v_pin_i and tanh(...).
  const double vs = g.coulomb_smoothing;
  double sw[3];
  for (int i = 0; i < 3; ++i)
    sw[i] = vs > 0.0 ? std::tanh(v_pin[i] / vs)
                     : std::copysign(v_pin[i] != 0.0 ? 1.0 : 0.0, v_pin[i]);
  double j_inv[9];
  inverse3(jacobian, j_inv);
  // rows of T^-1 J^-1 with T^-1 = [[1, 0, 0], [0, 1, 0], [0, -1, 1]]
  double m[9];
  for (int r = 0; r < 3; ++r) {
    m[r] = j_inv[r];
    m[3 + r] = j_inv[3 + r];
    m[6 + r] = j_inv[6 + r] - j_inv[3 + r];
  }
  for (std::size_t r = 0; r < 3; ++r)
    for (std::size_t i = 0; i < 3; ++i) {
      const double viscous = m[3 * i + r] * v_pin[i];  // [N per N m s/rad]
      const double coulomb = m[3 * i + r] * sw[i];     // [N per N m]
      if (r < 2) {
        y_tau[(TAU_VISCOUS + i) * 2 + r] = viscous;
        y_tau[(TAU_COULOMB + i) * 2 + r] = coulomb;
      } else if (i > 0) {
        y_n[N_VISCOUS + i - 1] = viscous;
        y_n[N_COULOMB + i - 1] = coulomb;
      }
    }
}

void CooperativeForce::compute(double w_delta) {
  for (int i = 0; i < 3; ++i) u_pd[i] = g.kd[i] * s[i];  // K_D s, (18)-(20)
  for (int r = 0; r < 2; ++r) {                          // f_hat = Y p_hat, (25)
    double sum = 0.0;
    for (std::size_t k = 0; k < GIERLAK_TAU_PARAMETERS; ++k) sum += y_tau[2 * k + r] * p_hat_tau[k];
    u_comp[r] = sum;
  }
  double sum = 0.0;
  for (std::size_t k = 0; k < GIERLAK_N_PARAMETERS; ++k) sum += y_n[k] * p_hat_n[k];
  u_comp[2] = sum;
  for (int i = 0; i < 3; ++i) u_force[i] = -lam[i];  // -Lambda
  // (34)-(35): a width of 0 is the signum as the proof writes it, else Remark 1's smoothing
  const double eps = g.robust_width_tau;
  const double norm = std::sqrt(s[0] * s[0] + s[1] * s[1] + eps * eps);
  double r[3];
  r[0] = norm > 0.0 ? -g.robust_tau * s[0] / norm : 0.0;  // (34): s_tau / ||s_tau||, smoothed
  r[1] = norm > 0.0 ? -g.robust_tau * s[1] / norm : 0.0;
  const double sign_n = static_cast<double>((s[2] > 0.0) - (s[2] < 0.0));
  r[2] = -g.robust_n * (g.robust_width_n > 0.0 ? std::tanh(s[2] / g.robust_width_n) : sign_n);  // (35)
  double U[3];
  for (int i = 0; i < 3; ++i) {
    u_robust[i] = -r[i];
    U[i] = u_pd[i] + u_comp[i] + u_force[i] + u_robust[i];  // (17)
  }
  double u[3];  // (A1): U = J^-T u
  for (int j = 0; j < 3; ++j)
    u[j] = jacobian[j] * U[0] + jacobian[3 + j] * U[1] + jacobian[6 + j] * U[2];
  // drive torques -> Pinocchio joint torques, T^T u with T = [[1, 0, 0], [0, 1, 0], [0, 1, 1]]
  torque[0] = u[0];
  torque[1] = u[1] + u[2];
  torque[2] = u[2];
  error[0] = e_tau[0];
  error[1] = e_tau[1];
  error[2] = (force_ref[0] - force[0]) - w_delta * delta[0];
}

void CooperativeForce::adapt(const double* gamma_tau, const double* gamma_n, double k_tau,
                             double k_n, double dt, double* rate_tau, double* rate_n) {
  const double norm_tau = std::sqrt(s[0] * s[0] + s[1] * s[1]);
  for (std::size_t k = 0; k < GIERLAK_TAU_PARAMETERS; ++k) {  // (38)
    const double ys = y_tau[2 * k] * s[0] + y_tau[2 * k + 1] * s[1];
    rate_tau[k] = gamma_tau[k] * (ys - k_tau * norm_tau * p_hat_tau[k]);
  }
  const double s_n = s[2];
  for (std::size_t k = 0; k < GIERLAK_N_PARAMETERS; ++k)  // (39)
    rate_n[k] = gamma_n[k] * (y_n[k] * s_n - k_n * std::abs(s_n) * p_hat_n[k]);
  for (std::size_t k = 0; k < GIERLAK_TAU_PARAMETERS; ++k) p_hat_tau[k] += dt * rate_tau[k];
  for (std::size_t k = 0; k < GIERLAK_N_PARAMETERS; ++k) p_hat_n[k] += dt * rate_n[k];
}

}  // namespace wbc
