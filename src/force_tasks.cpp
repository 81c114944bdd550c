// The rows of force_equality and force_limit (force_tasks.hpp), in the operation order of
// wbc.control.tasks.force_equality and wbc.control.tasks.force_limit, so that the rows are those of the NumPy
// law to the bit.
#include "force_tasks.hpp"

#include <cmath>
#include <utility>

namespace wbc {

namespace {

// NumPy's sign: -1, 0 (for either zero), 1, and NaN for NaN.
double np_sign(double x) {
  if (x > 0.0) return 1.0;
  if (x < 0.0) return -1.0;
  return x == 0.0 ? 0.0 : x;
}

// Element j of row i of A[:, qdd].
double& at(RowBlock A, std::size_t i, std::size_t j) {
  return A.data[static_cast<std::ptrdiff_t>(i) * A.row_stride +
                static_cast<std::ptrdiff_t>(j) * A.col_stride];
}

// Row i of A[:, qdd] = scale * J_n row `axis` (jacobian (6, nv) row-major).
void write_row(RowBlock A, std::size_t i, const double* jacobian, int axis, std::size_t nv,
               double scale) {
  const double* J = jacobian + static_cast<std::size_t>(axis) * nv;
  for (std::size_t j = 0; j < nv; ++j) at(A, i, j) = scale * J[j];
}

// Row i of A[:, qdd] = 0 (an inactive row).
void clear_row(RowBlock A, std::size_t i, std::size_t nv) {
  for (std::size_t j = 0; j < nv; ++j) at(A, i, j) = 0.0;
}

}  // namespace

SlidingWrench::SlidingWrench(std::vector<int> axes_, double dt_, std::size_t nv_)
    : axes(std::move(axes_)),
      dt(dt_),
      nv(nv_),
      gains(axes.size(), 0.0),
      phi(axes.size(), 0.0),
      phi_prev(axes.size(), 0.0),
      error(axes.size(), 0.0),
      f_prev(axes.size(), 0.0) {}

void SlidingWrench::reset() {
  for (std::size_t i = 0; i < size(); ++i) phi[i] = phi_prev[i] = 0.0;
  has_prev = false;
}

void SlidingWrench::measure(std::size_t i, const double* wrench, double& f, double& f_rate) {
  f = wrench[axes[i]];
  f_rate = has_prev ? (f - f_prev[i]) / dt : 0.0;
  f_prev[i] = f;
}

void SlidingWrench::update_phi(std::size_t i, double sigma, double sigma_rate, double k) {
  phi_prev[i] = phi[i];
  phi[i] = sigma + k * sigma_rate;  // eq. 18-19
  error[i] = sigma;
}

ForceEquality::ForceEquality(std::vector<int> axes_, double dt_, std::size_t nv_,
                             std::vector<double> reference_)
    : SlidingWrench(std::move(axes_), dt_, nv_), reference(std::move(reference_)) {}

void ForceEquality::compute(const double* wrench, const double* jacobian, RowBlock A, double* b,
                            double k, double switching_gain, double stiffness_sign) {
  for (std::size_t i = 0; i < size(); ++i) {
    double f, f_rate;
    measure(i, wrench, f, f_rate);
    update_phi(i, f - reference[i], f_rate, k);  // sigma of eq. 27-29
    write_row(A, i, jacobian, axes[i], nv, k);   // K_eq J_n (eq. 30)
    b[i] = stiffness_sign * -gains[i] * np_sign(phi[i]) * switching_gain;  // eq. 34
  }
  has_prev = true;
}

ForceLimit::ForceLimit(std::vector<int> axes_, double dt_, std::size_t nv_)
    : SlidingWrench(std::move(axes_), dt_, nv_), active(new bool[axes.size()]()) {}

void ForceLimit::reset() {
  SlidingWrench::reset();
  for (std::size_t i = 0; i < size(); ++i) active[i] = false;
}

void ForceLimit::compute_smc(const double* wrench, const double* jacobian, RowBlock A, double* b,
                             double k, double switching_gain, double stiffness_sign,
                             double f_max) {
  for (std::size_t i = 0; i < size(); ++i) {
    double f, f_rate;
    measure(i, wrench, f, f_rate);
    const double s = np_sign(f);
    update_phi(i, std::fabs(f) - f_max, s * f_rate, k);  // sigma of eq. 31-33 and its rate
    active[i] = phi[i] > 0.0;
    const double u = gains[i] * switching_gain;  // W_in u+ (eq. 22)
    if (active[i]) {
      write_row(A, i, jacobian, axes[i], nv, k * s);  // K_in sign(F) J_n (eq. 33)
      b[i] = -stiffness_sign * u;                     // eq. 34
    } else {
      clear_row(A, i, nv);
      b[i] = 0.0;
    }
  }
  has_prev = true;
}

void ForceLimit::compute_qp(const double* wrench, const double* jacobian, const double* drift,
                            RowBlock A, double* upper, double k, double f_max,
                            double stiffness_estimate, double barrier_rate,
                            double recovery_rate) {
  for (std::size_t i = 0; i < size(); ++i) {
    double f, f_rate;
    measure(i, wrench, f, f_rate);
    const double s = np_sign(f);
    const double sigma_rate = s * f_rate;
    update_phi(i, std::fabs(f) - f_max, sigma_rate, k);
    write_row(A, i, jacobian, axes[i], nv, -s);  // divided by K_in K_s: in m/s^2
    const double gamma = phi[i] > 0.0 ? recovery_rate : barrier_rate;
    upper[i] = (-gamma * phi[i] - sigma_rate) / (k * stiffness_estimate) + s * drift[axes[i]];
    active[i] = phi[i] > 0.0;
  }
  has_prev = true;
}

}  // namespace wbc
