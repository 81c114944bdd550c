// The fast path and the polish of one hqp level (src/hqp_level.hpp) as functions of wbc._core,
// called by wbc.solvers.hqp._LevelQP around ProxSuite's solve.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>

#include <Eigen/Core>
#include <optional>
#include <string>

#include "bindings.hpp"
#include "hqp_level.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using RowMap = Eigen::Map<const RowMatrix>;
using VecMap = Eigen::Map<const Eigen::VectorXd>;

[[noreturn]] void refuse(const char* fn, const char* arg, const std::string& want, const In& a) {
  throw nb::value_error((std::string(fn) + ": " + arg + " must be " + want + ", not " +
                         shape_text(a))
                            .c_str());
}

RowMap matrix(const char* fn, const char* arg, const In& a, std::size_t cols) {
  if (a.ndim() != 2 || a.shape(1) != cols)
    refuse(fn, arg, "(rows, " + std::to_string(cols) + ")", a);
  return RowMap(a.data(), static_cast<Eigen::Index>(a.shape(0)),
                static_cast<Eigen::Index>(a.shape(1)));
}

VecMap vector(const char* fn, const char* arg, const In& a, std::size_t size) {
  if (a.ndim() != 1 || a.shape(0) != size)
    refuse(fn, arg, "(" + std::to_string(size) + ",)", a);
  return VecMap(a.data(), static_cast<Eigen::Index>(size));
}

// The level's QP from its arrays, every shape checked against H's (nv, nv).
LevelQP level(const char* fn, const In& H, const In& g, const In& A, const In& b, const In& C,
              const In& lo, const In& up) {
  if (H.ndim() != 2 || H.shape(0) != H.shape(1)) refuse(fn, "H", "square (nv, nv)", H);
  const std::size_t nv = H.shape(0);
  const RowMap Hm = matrix(fn, "H", H, nv);
  const RowMap Am = matrix(fn, "A", A, nv);
  const RowMap Cm = matrix(fn, "C", C, nv);
  return LevelQP{Hm,
                 vector(fn, "g", g, nv),
                 Am,
                 vector(fn, "b", b, A.shape(0)),
                 Cm,
                 vector(fn, "lo", lo, C.shape(0)),
                 vector(fn, "up", up, C.shape(0))};
}

void bind_hqp_level(nb::module_& m) {
  m.def(
      "hqp_equality_optimum",
      [](In H, In g, In C, In lo, In up) -> std::optional<Eigen::VectorXd> {
        const std::size_t nv = H.ndim() == 2 ? H.shape(1) : 0;
        const double none = 0.0;
        const In A_empty(&none, {0, nv}), b_empty(&none, {0});
        const LevelQP qp = level("hqp_equality_optimum", H, g, A_empty, b_empty, C, lo, up);
        Eigen::VectorXd z;
        if (!equality_optimum(qp, z)) return std::nullopt;
        return z;
      },
      nb::arg("H"), nb::arg("g"), nb::arg("C"), nb::arg("lo"), nb::arg("up"),
      "z = -H^-1 g (Cholesky of the positive definite H, (nv, nv)) if it is finite and every "
      "row holds, lo <= C z <= up; None otherwise (H not positive definite to round-off, or a "
      "row violated: the level needs its QP). C-contiguous float64 arrays.");
  m.def(
      "hqp_polish",
      [](In H, In g, In A, In b, In C, In lo, In up, In dual_in,
         double tol) -> std::optional<Eigen::VectorXd> {
        const LevelQP qp = level("hqp_polish", H, g, A, b, C, lo, up);
        const VecMap dual = vector("hqp_polish", "dual_in", dual_in, C.shape(0));
        Eigen::VectorXd x;
        if (!polish_on_active_set(qp, dual, tol, x)) return std::nullopt;
        return x;
      },
      nb::arg("H"), nb::arg("g"), nb::arg("A"), nb::arg("b"), nb::arg("C"), nb::arg("lo"),
      nb::arg("up"), nb::arg("dual_in"), nb::arg("tol"),
      "The minimum-norm least-squares solution of the KKT system of min 1/2 z^T H z + g^T z "
      "s.t. A z = b and the rows of C active in dual_in (> tol: at up, < -tol: at lo), as an "
      "equality; None if it is not finite, leaves a bound by more than 1e-7 (1 + |C z|) or an "
      "equality by more than 1e-7 (1 + |b|) (keep the QP's point). C-contiguous float64 arrays.");
}

}  // namespace

WBC_CORE_PART(hqp_level, bind_hqp_level);

}  // namespace wbc
