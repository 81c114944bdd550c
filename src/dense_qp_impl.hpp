// The private half of DenseQP (dense_qp.hpp): ProxSuite's dense QP it owns, and its solve, which
// has a translation unit of its own (dense_qp_solve.cpp) so that each unit instantiating
// ProxSuite's templates compiles in under 30 s: dense_qp.cpp the set-up (init, update, the
// workspace), dense_qp_solve.cpp the iterations.
#pragma once

#include <proxsuite/proxqp/dense/dense.hpp>

#include "dense_qp.hpp"

namespace wbc {

struct DenseQP::Impl {
  Impl(Eigen::Index n, Eigen::Index n_eq, Eigen::Index n_in) : qp(n, n_eq, n_in) {}
  proxsuite::proxqp::dense::QP<double> qp;
};

// ProxSuite's iterations on a QP whose data init or update has set (dense_qp_solve.cpp).
void solve_prepared(proxsuite::proxqp::dense::QP<double>& qp);

}  // namespace wbc
