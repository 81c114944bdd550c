// The joint_limits task's bounds (joint_limits.hpp), in the operation order of
// wbc.control.tasks.limits.JointLimits. Python's max(a, b) / min(a, b) return a unless b is strictly
// larger / smaller: py_max / py_min below.
#include "joint_limits.hpp"

#include <cmath>
#include <limits>

namespace wbc {

namespace {

double py_max(double a, double b) { return b > a ? b : a; }
double py_min(double a, double b) { return b < a ? b : a; }

}  // namespace

void JointLimits::bounds(const double* q, const double* v, double* lower, double* upper,
                         double* error) const {
  const double inf = std::numeric_limits<double>::infinity();
  const double k_pos = 2.0 / (T * T);
  const std::size_t n = q_min.size();
  for (std::size_t i = 0; i < n; ++i) {
    const double qi = q[i], vi = v[i], a = a_max[i];
    double lo = -inf, hi = inf;
    if (position) {
      lo = k_pos * (q_min[i] - qi - vi * T);
      hi = k_pos * (q_max[i] - qi - vi * T);
      if (brake[i] > 0.0) {
        const double v_up = std::sqrt(brake[i] * py_max(q_max[i] - qi - vi * dt, 0.0));
        const double v_lo = -std::sqrt(brake[i] * py_max(qi + vi * dt - q_min[i], 0.0));
        hi = py_min(hi, (v_up - vi) / dt);
        lo = py_max(lo, (v_lo - vi) / dt);
      }
    }
    if (velocity) {
      lo = py_max(lo, (-v_max[i] - vi) / dt);
      hi = py_min(hi, (v_max[i] - vi) / dt);
    }
    if (acceleration) {
      lo = py_min(py_max(lo, -a), a);
      hi = py_min(py_max(hi, -a), a);
    }
    if (lo > hi) lo = hi = vi > 0 ? hi : lo;  // cannot stop in time: brake as hard as allowed
    lower[i] = lo;
    upper[i] = hi;
    const double below = qi - q_min[i], above = q_max[i] - qi;  // np.minimum: NaN propagates
    error[i] = std::isnan(below) || std::isnan(above) ? NAN : (above < below ? above : below);
  }
}

}  // namespace wbc
