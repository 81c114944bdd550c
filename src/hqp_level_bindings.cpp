// The fast path and the polish of one hqp level (src/hqp_level.hpp) as functions of wbc._core,
// called by wbc.solvers.hqp._LevelQP around ProxSuite's solve.
#include <nanobind/eigen/dense.h>
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/optional.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <Eigen/Core>
#include <optional>
#include <string>
#include <tuple>
#include <vector>

#include "bindings.hpp"
#include "hqp_level.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::c_contig, nb::device::cpu>;
// One group of inequality rows (C (m, n), lower (m,), upper (m,)).
using Rows = std::tuple<In, In, In>;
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

InequalityRows inequality_rows(const char* fn, const char* arg, const In& C, const In& lower,
                               const In& upper, std::size_t n) {
  const RowMap Cm = matrix(fn, arg, C, n);
  return InequalityRows{Cm, vector(fn, "lower", lower, C.shape(0)),
                        vector(fn, "upper", upper, C.shape(0))};
}

using RowMapOut = Eigen::Map<RowMatrix>;
using VecMapOut = Eigen::Map<Eigen::VectorXd>;

void check_out(const char* arg, const Out& a, std::size_t rows, std::size_t cols) {
  const bool ok = cols ? (a.ndim() == 2 && a.shape(0) == rows && a.shape(1) == cols)
                       : (a.ndim() == 1 && a.shape(0) == rows);
  if (!ok)
    throw nb::value_error((std::string("hqp_assemble_level: ") + arg + " must be (" +
                           std::to_string(rows) + (cols ? ", " + std::to_string(cols) : ",") +
                           "), not " + shape_text(a))
                              .c_str());
}

// The level's QP written into the workspace's H, g, C, lo, up (see assemble_level); returns A Z.
RowMatrix assemble(In x, std::optional<In> Z, In A, In b, In w_eq, In C_own, In lower_own,
                   In upper_own, In w_in, const std::vector<Rows>& kept, bool keep_feasible,
                   double eps, Out H, Out g, Out C, Out lo, Out up) {
  const char* fn = "hqp_assemble_level";
  if (x.ndim() != 1) refuse(fn, "x", "1-D (n,)", x);
  const std::size_t n = x.shape(0);
  std::optional<RowMap> Zm;
  if (Z) Zm.emplace(matrix(fn, "Z", *Z, Z->ndim() == 2 ? Z->shape(1) : 0));
  if (Z && Z->shape(0) != n) refuse(fn, "Z", "(" + std::to_string(n) + ", nz)", *Z);
  const std::size_t nz = Z ? Z->shape(1) : n, m_own = C_own.ndim() == 2 ? C_own.shape(0) : 0;
  const LevelRowsIn level{matrix(fn, "A", A, n), vector(fn, "b", b, A.shape(0)),
                          vector(fn, "w_eq", w_eq, A.shape(0)),
                          inequality_rows(fn, "C", C_own, lower_own, upper_own, n),
                          vector(fn, "w_in", w_in, m_own)};
  std::vector<InequalityRows> kept_rows;
  kept_rows.reserve(kept.size());
  std::size_t m_in = m_own;
  for (const auto& [Ck, lk, uk] : kept) {
    kept_rows.push_back(inequality_rows(fn, "kept C", Ck, lk, uk, n));
    m_in += Ck.shape(0);
  }
  const std::size_t nv = nz + m_own;
  check_out("H", H, nv, nv);
  check_out("g", g, nv, 0);
  check_out("C", C, m_in, nv);
  check_out("lo", lo, m_in, 0);
  check_out("up", up, m_in, 0);
  const auto idx = [](std::size_t k) { return static_cast<Eigen::Index>(k); };
  RowMatrix Zcopy;
  if (Zm) Zcopy = *Zm;
  RowMatrix AZ;
  assemble_level(VecMap(x.data(), idx(n)), Zm ? &Zcopy : nullptr, level, kept_rows.data(),
                 kept_rows.size(), keep_feasible, eps, RowMapOut(H.data(), idx(nv), idx(nv)),
                 VecMapOut(g.data(), idx(nv)), RowMapOut(C.data(), idx(m_in), idx(nv)),
                 VecMapOut(lo.data(), idx(m_in)), VecMapOut(up.data(), idx(m_in)), AZ);
  return AZ;
}

void bind_hqp_level(nb::module_& m) {
  m.def("hqp_assemble_level", &assemble, nb::arg("x"), nb::arg("Z").none(), nb::arg("A"),
        nb::arg("b"), nb::arg("w_eq"), nb::arg("C"), nb::arg("lower"), nb::arg("upper"),
        nb::arg("w_in"), nb::arg("kept"), nb::arg("keep_feasible"), nb::arg("eps"),
        nb::arg("H_out"), nb::arg("g_out"), nb::arg("C_out"), nb::arg("lo_out"),
        nb::arg("up_out"),
        "The QP of one hqp level in the null space Z (n, nz; None: the identity) of the levels "
        "above at x (n,), written into H_out (nv, nv), g_out (nv,), C_out (m_in, nv), lo_out "
        "and up_out (m_in,), nv = nz + m_own: H = (A Z)^T W (A Z) + eps I and diag(w_in) on the "
        "slacks, g = -(A Z)^T W (b - A x), the kept rows (a list of (C, lower, upper): the hard "
        "ones, then those of the levels above; widened to hold at y = 0 if keep_feasible) then "
        "the level's own with -I on its slacks. Returns A Z (m_eq, nz).");
  m.def(
      "hqp_null_space",
      [](In AZ, std::optional<In> Z, double rank_tolerance) -> std::optional<RowMatrix> {
        const char* fn = "hqp_null_space";
        if (AZ.ndim() != 2) refuse(fn, "AZ", "2-D (m, nz)", AZ);
        const RowMatrix AZm = matrix(fn, "AZ", AZ, AZ.shape(1));
        RowMatrix Zm, Z_next;
        if (Z) {
          if (Z->ndim() != 2 || Z->shape(1) != AZ.shape(1))
            refuse(fn, "Z", "(n, " + std::to_string(AZ.shape(1)) + ")", *Z);
          Zm = matrix(fn, "Z", *Z, AZ.shape(1));
        }
        if (!null_space_update(AZm, Z ? &Zm : nullptr, rank_tolerance, Z_next))
          return std::nullopt;
        return Z_next;
      },
      nb::arg("AZ"), nb::arg("Z").none(), nb::arg("rank_tolerance"),
      "Z V_perp (or V_perp if Z is None, the identity): V_perp the right singular vectors of "
      "AZ (m, nz) with singular values <= rank_tolerance (a Jacobi SVD); None if AZ is not "
      "finite.");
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
