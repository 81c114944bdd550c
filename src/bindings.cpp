// The Python module wbc._core: the compiled contact law (contact_law.hpp) over NumPy buffers.
//
// Every array is taken as a view, never copied: C-contiguous float64 (bool for `touched`), the
// outputs written in place. An array of another dtype or layout is refused (TypeError, nanobind's
// message), so an output is never a silent temporary copy; an array of the wrong shape raises
// ValueError naming the function, the argument and both shapes.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstddef>
#include <initializer_list>
#include <map>
#include <stdexcept>
#include <string>

#include "bindings.hpp"
#include "contact_law.hpp"

namespace nb = nanobind;
namespace wc = wbc::contact;

namespace {

using In = nb::ndarray<const double, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::c_contig, nb::device::cpu>;
using OutBool = nb::ndarray<bool, nb::c_contig, nb::device::cpu>;

constexpr long kAny = -1;  // a free extent in an expected shape

using wbc::shape_text;  // of an array (bindings.hpp); the expected shapes' overload is below

std::string shape_text(std::initializer_list<long> shape) {
  std::string s = "(";
  std::size_t k = 0;
  for (long e : shape) {
    if (k++) s += ", ";
    s += e == kAny ? std::string("n") : std::to_string(e);
  }
  return s + (shape.size() == 1 ? ",)" : ")");
}

// Raise ValueError unless `a` has the shape `shape` (kAny: any extent).
template <typename Array>
void check_shape(const char* fn, const char* name, const Array& a,
                 std::initializer_list<long> shape) {
  bool ok = a.ndim() == shape.size();
  std::size_t k = 0;
  for (long e : shape) {
    if (ok && e != kAny && static_cast<long>(a.shape(k)) != e) ok = false;
    ++k;
  }
  if (!ok)
    throw nb::value_error((std::string(fn) + ": " + name + " must have shape " +
                           shape_text(shape) + ", got " + shape_text(a))
                              .c_str());
}

// A table (rows, columns) checked for its number of columns.
wc::Table table(const char* fn, const char* name, const In& a, std::size_t columns) {
  check_shape(fn, name, a, {kAny, static_cast<long>(columns)});
  return {a.data(), a.shape(0)};
}

constexpr const char* kContactStepDoc = R"(Contact forces on the tool's ``N`` face and ``M`` side points, and their wrench.

The law, frames and signs are those of :mod:`wbc.sim.contact`; the tables those of
:mod:`wbc.sim.contact_kernel`. Every array is C-contiguous float64 (``touched``: bool) and is
used in place, never copied.

Args:
    R_tw: Tool orientation in world (3, 3).
    p_tw: Tool origin in world (3,) [m].
    v_tw: Linear velocity of the tool origin, world (3,) [m/s].
    w_tw: Angular velocity of the tool, world axes (3,) [rad/s].
    R_sw: Surface orientation in world (3, 3).
    p_sw: Surface origin in world (3,) [m].
    v_sw: Linear velocity of the surface origin, world (3,) [m/s].
    w_sw: Angular velocity of the surface, world axes (3,) [rad/s].
    points: Tool points ``(N + M, 3)`` in the tool frame, face rows first [m].
    weights: Their weights ``(N + M,)`` [-].
    n_face: ``N``.
    ball_center: Ball centre in the tool frame (3,) [m] (ball tool).
    ball_radius: Ball radius [m]; > 0 makes face point 0 the ball's lowest point along the
        surface normal, 0 keeps ``points[0]`` (flat tool).
    k_base: Surface stiffness outside the regions at this step [N/m]; on a sheet, the local
        layer's ``k_l``.
    k_sheet: The sheet's spring ``K_s`` [N/m] (:mod:`wbc.sim.sheet`); 0: no sheet.
    damping: Surface damping ``D_e`` [N s/m].
    mu: Coulomb friction coefficient [-].
    v_eps: Friction regularisation velocity [m/s].
    defects: Defect table ``(n_defects, 9)``.
    regions: Stiffness region table ``(n_regions, 5)``.
    obstacles: Obstacle table ``(n_obstacles, 13)``, its per-step columns at this step.
    side_reach: Largest distance of a side point from the tool origin [m].
    X: Output ``(N + M, 6)``: the points ``[x, y, z, xdot, ydot, zdot]`` in the surface frame,
        the velocity relative to the surface material [m], [m/s].
    F: Output ``(N + M, 3)``: force on the tool at each point, surface axes [N].
    pen: Output ``(N,)``: signed penetration of the face points [m] (on a sheet, below the
        deflected sheet).
    coef: Output ``(N,)``: friction coefficient ``-mu f_n / sqrt(|v_t|^2 + v_eps^2)``
        [N s/m] (the friction force is ``coef * v_t``).
    wrench_tool: Output (6,): ``[F; tau]`` about the tool origin, tool axes [N], [N m].
    wrench_world: Output (6,): the same in world axes.
    touched: Output ``(n_obstacles,)`` bool: whether each obstacle pushes a side point.

Returns:
    ``(elastic energy [J], total normal force [N], number of obstacles touched)``.

Raises:
    ValueError: an array of the wrong shape, or ``n_face`` outside ``[0, N + M]``.
)";

nb::tuple contact_step(In R_tw, In p_tw, In v_tw, In w_tw, In R_sw, In p_sw, In v_sw, In w_sw,
                       In points, In weights, long n_face, In ball_center, double ball_radius,
                       double k_base, double k_sheet, double damping, double mu, double v_eps,
                       In defects, In regions, In obstacles, double side_reach, Out X, Out F,
                       Out pen, Out coef, Out wrench_tool, Out wrench_world, OutBool touched) {
  const char* fn = "contact_step";
  check_shape(fn, "R_tw", R_tw, {3, 3});
  check_shape(fn, "p_tw", p_tw, {3});
  check_shape(fn, "v_tw", v_tw, {3});
  check_shape(fn, "w_tw", w_tw, {3});
  check_shape(fn, "R_sw", R_sw, {3, 3});
  check_shape(fn, "p_sw", p_sw, {3});
  check_shape(fn, "v_sw", v_sw, {3});
  check_shape(fn, "w_sw", w_sw, {3});
  check_shape(fn, "points", points, {kAny, 3});
  const long n_all = static_cast<long>(points.shape(0));
  check_shape(fn, "weights", weights, {n_all});
  if (n_face < 0 || n_face > n_all)
    throw nb::value_error(("contact_step: n_face must be in [0, " + std::to_string(n_all) +
                           "] (the rows of points), got " + std::to_string(n_face))
                              .c_str());
  check_shape(fn, "ball_center", ball_center, {3});
  const wc::Table defect_table = table(fn, "defects", defects, wc::DEFECT_COLUMNS);
  const wc::Table region_table = table(fn, "regions", regions, wc::REGION_COLUMNS);
  const wc::Table obstacle_table = table(fn, "obstacles", obstacles, wc::OBSTACLE_COLUMNS);
  check_shape(fn, "X", X, {n_all, 6});
  check_shape(fn, "F", F, {n_all, 3});
  check_shape(fn, "pen", pen, {n_face});
  check_shape(fn, "coef", coef, {n_face});
  check_shape(fn, "wrench_tool", wrench_tool, {6});
  check_shape(fn, "wrench_world", wrench_world, {6});
  check_shape(fn, "touched", touched, {static_cast<long>(obstacle_table.rows)});

  const wc::StepInputs in{R_tw.data(),
                          p_tw.data(),
                          v_tw.data(),
                          w_tw.data(),
                          R_sw.data(),
                          p_sw.data(),
                          v_sw.data(),
                          w_sw.data(),
                          points.data(),
                          weights.data(),
                          static_cast<std::size_t>(n_all),
                          static_cast<std::size_t>(n_face),
                          ball_center.data(),
                          ball_radius,
                          k_base,
                          k_sheet,
                          damping,
                          mu,
                          v_eps,
                          defect_table,
                          region_table,
                          obstacle_table,
                          side_reach};
  const wc::StepOutputs out{X.data(),           F.data(),           pen.data(), coef.data(),
                            wrench_tool.data(), wrench_world.data(), touched.data()};
  const wc::StepTotals totals = wc::contact_step(in, out);
  return nb::make_tuple(totals.elastic_energy, totals.force_normal, totals.n_touched);
}

void defects_height_and_gradient(In xy, In defects, Out h, Out grad) {
  const char* fn = "defects_height_and_gradient";
  check_shape(fn, "xy", xy, {kAny, 2});
  const long n = static_cast<long>(xy.shape(0));
  const wc::Table defect_table = table(fn, "defects", defects, wc::DEFECT_COLUMNS);
  check_shape(fn, "h", h, {n});
  check_shape(fn, "grad", grad, {n, 2});
  wc::defects_height_and_gradient(xy.data(), static_cast<std::size_t>(n), defect_table, h.data(),
                                  grad.data());
}

void regions_stiffness(In xy, double k_base, In regions, Out k) {
  const char* fn = "regions_stiffness";
  check_shape(fn, "xy", xy, {kAny, 2});
  const long n = static_cast<long>(xy.shape(0));
  const wc::Table region_table = table(fn, "regions", regions, wc::REGION_COLUMNS);
  check_shape(fn, "k", k, {n});
  wc::regions_stiffness(xy.data(), static_cast<std::size_t>(n), k_base, region_table, k.data());
}

double sheet_deflection(In penetration, In weights, double k_local, double k_sheet) {
  const char* fn = "sheet_deflection";
  check_shape(fn, "penetration", penetration, {kAny});
  check_shape(fn, "weights", weights, {static_cast<long>(penetration.shape(0))});
  return wc::sheet_deflection(penetration.data(), weights.data(), penetration.shape(0), k_local,
                              k_sheet);
}

}  // namespace

namespace wbc {

namespace {

std::map<std::string, BindPart>& core_parts() {
  static std::map<std::string, BindPart> parts;  // built on first use: no init-order question
  return parts;
}

}  // namespace

bool register_core_part(const char* name, BindPart bind) {
  if (!core_parts().emplace(name, bind).second)
    throw std::logic_error(std::string("wbc._core: two parts are named ") + name);
  return true;
}

void bind_core_parts(nanobind::module_& m) {
  for (const auto& [name, bind] : core_parts()) bind(m);
}

}  // namespace wbc

NB_MODULE(_core, m) {
  m.doc() =
      "wbc's compiled core: the contact law (wbc.sim.contact, wbc.sim.contact_kernel, "
      "wbc.sim.sheet) and the plant's control period (wbc.sim.plant).";
  wbc::bind_core_parts(m);

  m.def("contact_step", &contact_step, nb::arg("R_tw").noconvert(), nb::arg("p_tw").noconvert(),
        nb::arg("v_tw").noconvert(), nb::arg("w_tw").noconvert(), nb::arg("R_sw").noconvert(),
        nb::arg("p_sw").noconvert(), nb::arg("v_sw").noconvert(), nb::arg("w_sw").noconvert(),
        nb::arg("points").noconvert(), nb::arg("weights").noconvert(), nb::arg("n_face"),
        nb::arg("ball_center").noconvert(), nb::arg("ball_radius"), nb::arg("k_base"),
        nb::arg("k_sheet"), nb::arg("damping"), nb::arg("mu"), nb::arg("v_eps"),
        nb::arg("defects").noconvert(), nb::arg("regions").noconvert(),
        nb::arg("obstacles").noconvert(), nb::arg("side_reach"), nb::arg("X").noconvert(),
        nb::arg("F").noconvert(), nb::arg("pen").noconvert(), nb::arg("coef").noconvert(),
        nb::arg("wrench_tool").noconvert(), nb::arg("wrench_world").noconvert(),
        nb::arg("touched").noconvert(), kContactStepDoc);

  m.def("defects_height_and_gradient", &defects_height_and_gradient, nb::arg("xy").noconvert(),
        nb::arg("defects").noconvert(), nb::arg("h").noconvert(), nb::arg("grad").noconvert(),
        "Fill ``h`` (N,) [m] and ``grad`` (N, 2) [-] with the defect height and its gradient\n"
        "``(dh/dx, dh/dy)`` at the points ``xy`` (N, 2) [m] of the surface frame (the defect\n"
        "table of :func:`wbc.sim.contact_kernel.pack_defects`).");

  m.def("regions_stiffness", &regions_stiffness, nb::arg("xy").noconvert(), nb::arg("k_base"),
        nb::arg("regions").noconvert(), nb::arg("k").noconvert(),
        "Fill ``k`` (N,) [N/m] with the stiffness at the points ``xy`` (N, 2) [m]: the last\n"
        "region holding the point, else ``k_base`` (the region table of\n"
        ":func:`wbc.sim.contact_kernel.pack_regions`).");

  m.def("sheet_deflection", &sheet_deflection, nb::arg("penetration").noconvert(),
        nb::arg("weights").noconvert(), nb::arg("k_local"), nb::arg("k_sheet"),
        "The sheet's deflection ``s`` [m] that balances the face points pressing it\n"
        "(:func:`wbc.sim.sheet.sheet_deflection`).");
}
