// The null-space recursion (nullspace.hpp) as wbc._core.NullspaceCore, the engine of
// wbc.solvers.nullspace.NullspaceSolver.
//
// The rows are taken as float64 C-contiguous views (another dtype or layout is converted, as
// NumPy would); the solution is written into the caller's array, which must be float64,
// C-contiguous and of shape (n,) (never a silent temporary copy). A wrong shape raises ValueError
// naming the group and the argument.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <string>
#include <vector>

#include "bindings.hpp"
#include "nullspace.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::c_contig, nb::device::cpu>;

constexpr const char* kWhere = "NullspaceCore.solve";

[[noreturn]] void refuse(const std::string& place, const std::string& cause) {
  throw nb::value_error((std::string(kWhere) + ": " + place + " " + cause).c_str());
}

// The solver and the buffers of its calls (reused: a call allocates no C++ memory once warm).
struct PyNullspace {
  NullspaceCore core;
  std::vector<In> arrays;  // the views of one call, held during it
  std::vector<EqualityRows> groups;
  std::vector<std::size_t> ranks;
  NonFiniteRows bad;

  PyNullspace(std::size_t n, double tol) : core(n, tol) {}
};

// `item` (groups[g]) as a view of a float64 array, or a TypeError naming it.
In view(nb::handle item, std::size_t g, const char* name) {
  In a;
  if (!nb::try_cast<In>(item, a))
    throw nb::type_error((std::string(kWhere) + ": groups[" + std::to_string(g) + "] " + name +
                          " must be a float64 array")
                             .c_str());
  return a;
}

nb::tuple solve(PyNullspace& self, nb::list groups, Out x) {
  const std::size_t n = self.core.n();
  if (x.ndim() != 1 || x.shape(0) != n)
    refuse("x", "must have shape (" + std::to_string(n) + ",), got " + shape_text(x));
  const std::size_t count = groups.size();
  self.arrays.clear();
  self.groups.clear();
  for (std::size_t g = 0; g < count; ++g) {
    const std::string place = "groups[" + std::to_string(g) + "]";
    nb::handle entry = groups[g];
    if (!nb::isinstance<nb::tuple>(entry) || nb::len(entry) != 3)
      throw nb::type_error(
          (std::string(kWhere) + ": " + place + " must be a tuple (A, b, w or None)").c_str());
    const nb::tuple item = nb::borrow<nb::tuple>(entry);
    const In A = view(item[0], g, "A");
    if (A.ndim() != 2 || A.shape(1) != n)
      refuse(place + " A", "must have shape (m, " + std::to_string(n) + "), got " + shape_text(A));
    const std::size_t m = A.shape(0);
    const In b = view(item[1], g, "b");
    if (b.ndim() != 1 || b.shape(0) != m)
      refuse(place + " b", "must have shape (" + std::to_string(m) + ",) (the rows of A), got " +
                               shape_text(b));
    EqualityRows rows{A.data(), b.data(), nullptr, m};
    self.arrays.push_back(A);
    self.arrays.push_back(b);
    nb::handle w_item = item[2];
    if (!w_item.is_none()) {
      const In w = view(w_item, g, "w");
      if (w.ndim() != 1 || w.shape(0) != m)
        refuse(place + " w", "must have shape (" + std::to_string(m) +
                                 ",) (the rows of A) or be None, got " + shape_text(w));
      rows.w = w.data();
      self.arrays.push_back(w);
    }
    self.groups.push_back(rows);
  }
  self.ranks.resize(count);
  bool solved = false;
  try {
    solved = self.core.solve(self.groups.data(), count, x.data(), self.ranks.data(), self.bad);
  } catch (const SvdNotConverged& exc) {
    self.arrays.clear();
    nb::object error = nb::module_::import_("numpy.linalg").attr("LinAlgError");
    PyErr_SetString(error.ptr(), exc.what());
    throw nb::python_error();
  }
  self.arrays.clear();
  if (!solved) {
    nb::list rows;
    for (std::size_t r : self.bad.rows) rows.append(r);
    return nb::make_tuple(nb::none(), nb::make_tuple(self.bad.group, rows));
  }
  nb::list ranks;
  for (std::size_t r : self.ranks) ranks.append(r);
  return nb::make_tuple(ranks, nb::none());
}

constexpr const char* kSolveDoc =
    R"(The recursion of Solanes 2018, eq. 7-8, over ``groups`` in priority order.

Args:
    groups: A list of tuples ``(A, b, w)``: equality rows ``A x = b``, ``A`` (m, n), ``b`` (m,),
        ``w`` (m,) the row weights [-] (the rows are scaled by ``sqrt(w)``) or None (unweighted:
        the hard rows). A group may have no rows.
    x: Output (n,), float64, C-contiguous: the solution (left untouched when refused).

Returns:
    ``(ranks, None)``: the rank of ``A_i N_{i-1}`` per group (singular values above the
    tolerance); or ``(None, (group, rows))`` when the rows ``rows`` of the group ``group`` (the
    first such group) hold a NaN or an infinity: nothing is factorised then.

Raises:
    ValueError: an array of the wrong shape (naming the group and the argument).
    TypeError: a group that is not a tuple of three, or a row array that is not numeric.
    numpy.linalg.LinAlgError: a group's SVD did not converge.
)";

void bind_nullspace(nb::module_& m) {
  nb::class_<PyNullspace>(m, "NullspaceCore",
                          "The pseudoinverse / null-space recursion of task priority (the engine "
                          "of wbc.solvers.nullspace.NullspaceSolver; see src/nullspace.hpp).")
      .def(nb::init<std::size_t, double>(), nb::arg("n"), nb::arg("singular_value_tolerance"),
           "n: the number of unknowns; singular values s <= singular_value_tolerance (> 0) "
           "are dropped from each pseudoinverse.")
      .def_prop_ro("n", [](const PyNullspace& s) { return s.core.n(); })
      .def_prop_ro("singular_value_tolerance",
                   [](const PyNullspace& s) { return s.core.singular_value_tolerance(); })
      .def("solve", &solve, nb::arg("groups"), nb::arg("x").noconvert(), kSolveDoc);
}

}  // namespace

WBC_CORE_PART(nullspace, bind_nullspace);

}  // namespace wbc
