// Piecewise-linear keyframe schedules (wbc.sim.schedule), read by the plant at every step.
//
// Keys (t_i, v_i) with strictly increasing times; between two keys the value is interpolated,
// v(t) = v_i + (t - t_i) k_i with the segment's slope k_i = (v_{i+1} - v_i) / (t_{i+1} - t_i);
// before the first key the first value, after the last key the last value, and the rate is the
// slope of the segment holding t (right-sided at a key) and zero outside [t_0, t_n). The slopes
// are the ones wbc.sim.schedule.Schedule computed, so both give the same bits.
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace wbc {

struct Schedule {
  std::vector<double> times;   // (n,) [s], strictly increasing
  std::vector<double> values;  // (n, dim) row-major, unit of the scheduled quantity
  std::vector<double> slopes;  // (n - 1, dim) row-major [unit/s]
  std::size_t dim = 0;

  bool empty() const { return times.empty(); }

  // The value (dim,) and the rate (dim,) at time t [s].
  void value_and_rate(double t, double* value, double* rate) const {
    const std::size_t n = times.size();
    // bisect_right(times, t) - 1: the key at or before t
    const long i = static_cast<long>(std::upper_bound(times.begin(), times.end(), t) -
                                     times.begin()) - 1;
    if (i < 0 || i >= static_cast<long>(n) - 1) {
      const double* v = &values[(i < 0 ? 0 : n - 1) * dim];
      for (std::size_t k = 0; k < dim; ++k) {
        value[k] = v[k];
        rate[k] = 0.0;
      }
      return;
    }
    const double s = t - times[i];
    const double* v = &values[i * dim];
    const double* slope = &slopes[i * dim];
    for (std::size_t k = 0; k < dim; ++k) {
      value[k] = v[k] + s * slope[k];
      rate[k] = slope[k];
    }
  }
};

}  // namespace wbc
