// The time laws of the pose and force references (wbc.control.references), evaluated every tick.
//
// Each keeps the operation order of the Python it replaced (Python's x**n is the C library's pow), so
// that the references give the same bits. Units: [s], [m], [rad], [N].
#pragma once

namespace wbc {

// A 0 -> 1 speed ramp sigma(x) = 3 x^2 - 2 x^3, x = t / T, and its integral: out = (integral of
// sigma [s], sigma [-], d sigma / dt [1/s]) at t [s] (wbc.control.references.smoothstep_integral).
void smoothstep_integral(double t, double duration, double out[3]);

// The two-sigmoid pulse of Gierlak (A18) and (A27), y = y_max [s(w (t - t_s)) - s(w (t - t_k))]:
// out = (y, y', y'', integral of y from 0 to t) (wbc.control.references.sigmoid_pulse).
void sigmoid_pulse(double t, double peak, double rate, double t_on, double t_off, double out[4]);

// A circle c + r [cos th, sin th, 0] with a smoothly ramped phase (wbc.control.references.Circle).
struct Circle {
  double center[3];
  double radius;      // [m]
  double omega;       // [rad/s], signed by the direction
  double rpy[3];      // constant orientation [rad]
  double start_time;  // [s]
  double ramp_time;   // [s]
  double start_angle; // [rad]

  // The pose p (6), its rate pd (6) and acceleration pdd (6) at t [s].
  void evaluate(double t, double* p, double* pd, double* pdd) const;
};

// Gierlak (A20)-(A27): point D on a circle of the plane z = w at the speed (A27)
// (wbc.control.references.SigmoidCircle).
struct SigmoidCircle {
  double center[2];   // (x_O, y_O) [m]
  double radius;      // R [m]
  double height;      // w [m]
  double start_angle; // phi_0 [rad]
  double max_speed;   // c'_dmax [m/s]
  double rate;        // w_tau [1/s]
  double start_time, stop_time;  // t_tau_s, t_tau_k [s]
  double direction;   // +1 counter-clockwise, -1 clockwise seen from above
  double rpy[3];      // orientation [rad]

  void evaluate(double t, double* p, double* pd, double* pdd) const;
};

}  // namespace wbc
