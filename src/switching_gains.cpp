// The switching-gain laws (switching_gains.hpp), in the operation order of
// wbc.control.updaters.switching_gain (np.sign: -1, 0 or 1, NaN for NaN).
#include "switching_gains.hpp"

#include <cmath>

namespace wbc {

namespace {

double np_sign(double x) {
  if (std::isnan(x)) return x;
  return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0);
}

}  // namespace

void equality_switching_step(const double* phi, const double* phi_prev, double* gains,
                             std::int64_t* same_run, std::size_t n, int relaxation, double step) {
  for (std::size_t i = 0; i < n; ++i) {
    double same = np_sign(phi[i]) * np_sign(phi_prev[i]);
    if (relaxation > 1) {  // pairs in a row with the same sign, this one included
      same_run[i] = same > 0 ? same_run[i] + 1 : 0;
      if (same > 0 && same_run[i] < relaxation) same = 0.0;
    }
    gains[i] = std::abs(gains[i] + step * same);  // eq. 21
  }
}

void inequality_switching_step(const double* phi, const double* phi_prev, double* gains,
                               std::int64_t* violated_run, std::size_t n, int relaxation,
                               double step, bool adapt) {
  for (std::size_t i = 0; i < n; ++i) {
    const bool was = phi_prev[i] > 0.0, now = phi[i] > 0.0;
    violated_run[i] = was ? violated_run[i] + 1 : 0;
    if (!adapt) continue;
    double f = was && now && violated_run[i] >= relaxation ? 1.0 : 0.0;
    if (was && !now) f = -1.0;
    gains[i] = std::abs(gains[i] + step * f);  // eq. 22
  }
}

}  // namespace wbc
