// The references' time laws (references.hpp).
#include "references.hpp"

#include <algorithm>
#include <cmath>
#include <math.h>

namespace wbc {

namespace {

// Python's x ** y for floats: the C library's pow, called as a function. The compiler would
// otherwise fold pow(x, 2) into x * x, which rounds differently from the library's pow.
double (*volatile library_pow)(double, double) = ::pow;
double py_pow(double x, double y) { return library_pow(x, y); }

// 1 / (1 + exp(-x)) without overflow.
double logistic(double x) {
  if (x >= 0.0) return 1.0 / (1.0 + std::exp(-x));
  const double e = std::exp(x);
  return e / (1.0 + e);
}

// ln(1 + exp(x)) without overflow (the integral of the logistic function); max(x, 0) is
// Python's max(x, 0.0), which returns x unless 0.0 is larger.
double softplus(double x) { return (0.0 > x ? 0.0 : x) + std::log1p(std::exp(-std::abs(x))); }

}  // namespace

void smoothstep_integral(double t, double duration, double out[3]) {
  if (duration <= 0.0 || t >= duration) {
    out[0] = (0.0 > t ? 0.0 : t) - (duration > 0 ? 0.5 * duration : 0.0);
    out[1] = 1.0;
    out[2] = 0.0;
    return;
  }
  if (t <= 0.0) {
    out[0] = out[1] = out[2] = 0.0;
    return;
  }
  const double x = t / duration;
  out[0] = duration * (py_pow(x, 3) - 0.5 * py_pow(x, 4));
  out[1] = 3 * py_pow(x, 2) - 2 * py_pow(x, 3);
  out[2] = (6 * x - 6 * py_pow(x, 2)) / duration;
}

void sigmoid_pulse(double t, double peak, double rate, double t_on, double t_off, double out[4]) {
  const double a = rate * (t - t_on), b = rate * (t - t_off);
  const double sa = logistic(a), sb = logistic(b);
  const double da = sa * (1.0 - sa), db = sb * (1.0 - sb);
  out[0] = peak * (sa - sb);  // (A18) / (A27)
  out[1] = peak * rate * (da - db);
  out[2] = peak * rate * rate * (da * (1.0 - 2.0 * sa) - db * (1.0 - 2.0 * sb));
  const double zero = softplus(-rate * t_on) - softplus(-rate * t_off);
  out[3] = peak / rate * (softplus(a) - softplus(b) - zero);
}

void Circle::evaluate(double t, double* p, double* pd, double* pdd) const {
  double s[3];
  smoothstep_integral(t - start_time, ramp_time, s);
  const double th = start_angle + omega * s[0];
  const double w = omega * s[1], dw = omega * s[2];
  const double c = std::cos(th), si = std::sin(th), r = radius;
  p[0] = center[0] + r * c;
  p[1] = center[1] + r * si;
  p[2] = center[2] + r * 0.0;
  for (int k = 0; k < 3; ++k) p[3 + k] = rpy[k];
  std::fill(pd, pd + 6, 0.0);
  std::fill(pdd, pdd + 6, 0.0);
  const double rw = r * w, rdw = r * dw, rww = r * w * w;
  pd[0] = rw * -si;
  pd[1] = rw * c;
  pdd[0] = rdw * -si - rww * c;
  pdd[1] = rdw * c - rww * si;
}

void SigmoidCircle::evaluate(double t, double* p, double* pd, double* pdd) const {
  double pulse[4];  // (s', s'', -, s): the speed (A27), its rate and the arc length
  sigmoid_pulse(t, max_speed, rate, start_time, stop_time, pulse);
  const double s = pulse[3], sd = pulse[0], sdd = pulse[1];
  const double k = direction, r = radius;
  const double phi = start_angle + k * s / r;
  const double c = std::cos(phi), si = std::sin(phi);
  p[0] = center[0] + r * c;  // (A20), (A21)
  p[1] = center[1] + r * si;
  p[2] = height;
  for (int j = 0; j < 3; ++j) p[3 + j] = rpy[j];
  std::fill(pd, pd + 6, 0.0);
  std::fill(pdd, pdd + 6, 0.0);
  pd[0] = -k * sd * si;  // (A26) with c' of (A27)
  pd[1] = k * sd * c;
  pdd[0] = -k * sdd * si - sd * sd / r * c;
  pdd[1] = k * sdd * c - sd * sd / r * si;
}

}  // namespace wbc
