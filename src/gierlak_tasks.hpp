// The per-tick numerics of Gierlak's cooperative position/force law (Gierlak 2021, (5)-(39))
// on the paper's 3-DOF arm: the measured signals and errors of the cooperative_force task
// (wbc.papers.gierlak2021.cooperative_force.CooperativeForce), its rows tau = T^T J^T U of (17), and one
// Euler step of the parameter adaptation (38)-(39) (wbc.papers.gierlak2021.parameter_adaptation).
//
// Task axes c = (x_D, y_D, -z_D) [m]: two tangential directions and the normal pointing into
// the surface. q, q' are the paper's coordinates (q3 absolute, q = T q_pin). The regressors
// Y_tau (2 x 19), Y_n (1 x 13) of (23)-(24) are written out from (A1)-(A10) here
// (gierlak_regressors); wbc.papers.gierlak2021.regressor derives them symbolically.
#pragma once

#include <array>
#include <cstddef>

namespace wbc {

// Critically damped second-order filter y'' = w^2 (u - y) - 2 w y', w = 2 pi f_c, discretised
// exactly for u held over each period (zero-order hold); gives a smoothed signal and its rate.
struct StateVariableFilter {
  std::array<double, 4> ad;  // exp(A dt), row-major, A = [[0, 1], [-w^2, -2w]]
  std::array<double, 2> bd;  // its input column
  std::array<double, 2> x{0.0, 0.0};  // (y, y') [unit, unit/s]
  bool started = false;

  StateVariableFilter(double cutoff_hz, double dt);
  void reset();
  // Feed one sample u; x holds (y, y') after it (the first sample initialises y = u at rest).
  void step(double u);
};

constexpr std::size_t GIERLAK_TAU_PARAMETERS = 19;  // p_tau of (A28)
constexpr std::size_t GIERLAK_N_PARAMETERS = 13;    // p_n of (A29)

// Y_tau (2 x 19, column-major: element (r, k) at k * 2 + r) and Y_n (13) of (23)-(24) in the
// regressor's axes (x, y, z up) at paper coordinates q, q' [rad, rad/s], v (14) and v'
// [m/s, m/s, N/s and per s] in those axes, geometry (l1, l2, l3 [m], g [m/s^2]) and the
// Coulomb smoothing v_s [rad/s] (0: sign). Columns ordered as (A28), (A29).
// Throws std::domain_error where the Jacobian (A3) is singular.
void gierlak_regressors(const double* q, const double* qd, const double* v, const double* vd,
                        const double* geometry, double smoothing, double* y_tau, double* y_n);

struct CooperativeForceGains {
  double d1, l1, l2, l3, d5;   // geometry of (A2) [m]
  double gravity;              // g [m/s^2] of (A10)
  double stiffness;            // K_e of (7) [N/m]
  double lambda_tau[2];        // Lambda_tau [1/s]
  double lambda_n;             // Lambda_n [1/s]
  double kd[3];                // K_Dtau1, K_Dtau2 [kg/s], K_Dn [s]
  double robust_tau, robust_n;              // K_tau, K_n [N] of (34)-(35)
  double robust_width_tau, robust_width_n;  // epsilon_tau [m/s], epsilon_n [N/s]
  double coulomb_smoothing;    // v_s [rad/s] (0: sign)
  bool joint_friction;         // friction (A9) on the Pinocchio joints instead of the paper's
};

struct CooperativeForce {
  CooperativeForceGains g;
  StateVariableFilter force_filter;  // gives F_en'
  StateVariableFilter accel_filter;  // gives c_n''

  // Signals of the tick (task axes).
  double q[3], qd[3];          // paper coordinates [rad, rad/s]
  double v_pin[3];             // Pinocchio joint velocities [rad/s]
  double c[3], c_dot[3];       // point D [m, m/s]
  double jacobian[9];          // dc/dq, row-major [m/rad]
  double lam[3];               // Lambda: measured force on the robot at D [N]
  double force[2];             // F_en [N], F_en' [N/s]
  double force_ref[3];         // F_end, F_end', F_end'' [N, N/s, N/s^2]
  double e_tau[2], e_tau_dot[2];                  // (5) [m, m/s]
  double delta[3];             // delta, delta', delta'' of (7) [m, m/s, m/s^2]
  double s[3], v[3], v_dot[3];                    // (9)-(10), (14) and its rate
  double v_xyz[3], v_dot_xyz[3];                  // S v, S v' (the regressor's axes)
  // Y_tau column-major (element (r, k) at k * 2 + r, as the CasADi buffer writes it) and Y_n.
  double y_tau[2 * GIERLAK_TAU_PARAMETERS], y_n[GIERLAK_N_PARAMETERS];

  // Estimates (A28)-(A29) and their initial values.
  double p_hat_tau[GIERLAK_TAU_PARAMETERS], p_hat_n[GIERLAK_N_PARAMETERS];
  double p_hat_tau0[GIERLAK_TAU_PARAMETERS], p_hat_n0[GIERLAK_N_PARAMETERS];

  // The parts of U (17), the Pinocchio joint torques and the logged error.
  double u_pd[3], u_comp[3], u_force[3], u_robust[3], torque[3];
  double error[3];  // e_tau [m, m], F~_en - w_delta delta [N]

  CooperativeForce(const CooperativeForceGains& gains, double dt, double force_filter_hz,
                   double acceleration_filter_hz, const double* p_tau0, const double* p_n0);

  // Filters at rest, estimates back to p_hat(0).
  void reset();

  // Point D (A2) and dc/dq (A3) in task axes at paper coordinates q [m, m/rad].
  void kinematics(const double* q_paper, double* c_out, double* jacobian_out) const;

  // Measurements, errors (5)-(7), s (9)-(10), v (14) and v' from q_pin, v_pin (3,), the tool's
  // rotation to world (3x3 row-major), wrench_in_tool (first 3 used) and the references
  // (path position, rate, acceleration: first 3 of each; F_end and its two rates).
  // Advances both filters once, then evaluates the regressors (finish_regressors included).
  void measure(const double* q_pin, const double* v_pin_in, const double* rotation,
               const double* wrench, const double* ref, const double* ref_d,
               const double* ref_dd, double f_end, double f_end_d, double f_end_dd,
               double w_delta);

  // After y_tau, y_n hold the regressor at (q, q', S v, S v'): the normal row to task axes
  // (f_c = S f_xyz) and, for joint friction, the columns of p8..p13 replaced (by measure).
  void finish_regressors();

  // (17) as Pinocchio joint torques, tau = T^T J^T U; fills the parts, torque and error.
  void compute(double w_delta);

  // One Euler step of (38)-(39) with Gamma diagonals gamma_tau (19), gamma_n (13); writes the
  // rates into rate_tau, rate_n and adds dt times them to the estimates.
  void adapt(const double* gamma_tau, const double* gamma_n, double k_tau, double k_n,
             double dt, double* rate_tau, double* rate_n);
};

}  // namespace wbc
