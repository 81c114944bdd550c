// ProxSuite's iterations for DenseQP (see dense_qp_impl.hpp: why a unit of their own).
#include "dense_qp_impl.hpp"

namespace wbc {

void solve_prepared(proxsuite::proxqp::dense::QP<double>& qp) { qp.solve(); }

}  // namespace wbc
