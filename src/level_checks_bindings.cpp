// The singular values of a matrix, compiled (the one-sided Jacobi sweeps of src/nullspace.cpp):
// what the tests and a user's checks of a level's conditioning call. The residuals of a tick's
// solution and the rank check of Solanes 4.6.2 are on the problem itself (src/problem_rows.cpp).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <algorithm>

#include "bindings.hpp"
#include "nullspace.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Array = nb::ndarray<nb::numpy, double>;

void bind_level_checks(nb::module_& m) {
  m.def(
      "singular_values",
      [](In A) {
        if (A.ndim() != 2) throw nb::value_error("singular_values: A must be 2-D (m, n)");
        const std::size_t m_rows = A.shape(0), n = A.shape(1), k = std::min(m_rows, n);
        auto* s = new double[k ? k : 1];
        nb::capsule owner(s, [](void* p) noexcept { delete[] static_cast<double*>(p); });
        if (!singular_values(A.data(), m_rows, n, s))
          throw nb::value_error("singular_values: the Jacobi sweeps did not converge");
        const std::size_t shape[1] = {k};
        return Array(s, 1, shape, owner);
      },
      nb::arg("A"), nb::rv_policy::move,
      "The min(m, n) singular values of A (m, n), largest first (one-sided Jacobi, no LAPACK).");
}

}  // namespace

WBC_CORE_PART(level_checks, bind_level_checks);

}  // namespace wbc
