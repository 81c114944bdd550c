// Gierlak's cooperative force law (gierlak_tasks.hpp) as classes of wbc._core: the
// cooperative_force task (wbc.papers.gierlak2021.cooperative_force) makes one CooperativeForceCore, whose
// signals, estimates and parts of U are NumPy views of the arrays here; the parameter_adaptation
// updater steps its estimates (38)-(39) in place.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>
#include <nanobind/stl/vector.h>

#include <cstddef>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "bindings.hpp"
#include "gierlak_tasks.hpp"

namespace nb = nanobind;

namespace wbc {

namespace {

using In = nb::ndarray<const double, nb::ndim<1>, nb::device::cpu>;  // any stride
using Vec = nb::ndarray<const double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Mat = nb::ndarray<const double, nb::ndim<2>, nb::c_contig, nb::device::cpu>;
using Out = nb::ndarray<double, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
using Block = nb::ndarray<double, nb::ndim<2>, nb::device::cpu>;  // a column slice: any strides
using View1 = nb::ndarray<nb::numpy, double, nb::ndim<1>>;
using View2 = nb::ndarray<nb::numpy, double, nb::ndim<2>>;

void fail(const std::string& where, const std::string& what) {
  throw nb::value_error((where + ": " + what).c_str());
}

// The first three entries of a reference's output (position or its rates), any stride.
void first3(const char* where, const char* name, const In& a, double* out) {
  if (a.shape(0) < 3)
    fail(where, std::string(name) + " must have at least 3 values, got shape " + shape_text(a));
  for (std::size_t i = 0; i < 3; ++i) out[i] = a.data()[i * a.stride(0)];
}

std::vector<double> checked(const char* where, const char* name, const std::vector<double>& v,
                            std::size_t n) {
  if (v.size() != n)
    fail(where, std::string(name) + " must have " + std::to_string(n) + " values, got " +
                    std::to_string(v.size()));
  return v;
}

template <std::size_t N>
View1 view(double (&values)[N]) {
  return View1(values, {N});
}

void bind_gierlak(nb::module_& m) {
  const auto ref = nb::rv_policy::reference_internal;  // the view keeps the task alive

  m.def(
      "gierlak_regressors",
      [](Vec q, Vec qd, Vec v, Vec vd, Vec geometry, double smoothing) {
        const char* where = "gierlak_regressors";
        need(where, "q", q, 3);
        need(where, "qd", qd, 3);
        need(where, "v", v, 3);
        need(where, "vd", vd, 3);
        need(where, "geometry", geometry, 4);
        double* y_tau = new double[2 * GIERLAK_TAU_PARAMETERS];
        double* y_n = new double[GIERLAK_N_PARAMETERS];
        nb::capsule own_tau(y_tau, [](void* p) noexcept { delete[] static_cast<double*>(p); });
        nb::capsule own_n(y_n, [](void* p) noexcept { delete[] static_cast<double*>(p); });
        try {
          gierlak_regressors(q.data(), qd.data(), v.data(), vd.data(), geometry.data(),
                             smoothing, y_tau, y_n);
        } catch (const std::domain_error& e) {
          fail(where, e.what());
        }
        return std::make_tuple(View2(y_tau, {GIERLAK_TAU_PARAMETERS, 2}, own_tau),
                               View1(y_n, {GIERLAK_N_PARAMETERS}, own_n));
      },
      nb::arg("q"), nb::arg("qd"), nb::arg("v"), nb::arg("vd"), nb::arg("geometry"),
      nb::arg("smoothing"),
      "Y_tau transposed (19, 2) and Y_n (13,) of Gierlak (23)-(24) in axes (x, y, z up) at "
      "paper coordinates q, q', v (14), v', geometry (l1, l2, l3 [m], g [m/s^2]), v_s [rad/s].");

  nb::class_<StateVariableFilter>(
      m, "StateVariableFilterCore",
      "Critically damped second-order filter giving a smoothed signal and its rate, discretised "
      "exactly (zero-order hold) (wbc.papers.gierlak2021.cooperative_force.StateVariableDifferentiator).")
      .def(nb::init<double, double>(), nb::arg("cutoff_hz"), nb::arg("dt"),
           "Cut-off f_c [Hz], sample period dt [s].")
      .def("reset", &StateVariableFilter::reset, "At rest; the next input initialises it.")
      .def(
          "step",
          [](StateVariableFilter& f, double u) {
            f.step(u);
            return std::make_tuple(f.x[0], f.x[1]);
          },
          nb::arg("u"), "Feed one sample; returns (y, y') [unit of u, unit/s] after it.");

  nb::class_<CooperativeForce>(
      m, "CooperativeForceCore",
      "Signals, rows and parameter adaptation of Gierlak's cooperative force law "
      "(wbc.papers.gierlak2021.cooperative_force.CooperativeForce; Gierlak 2021 (5)-(39)).")
      .def(
          "__init__",
          [](CooperativeForce* self, const std::vector<double>& geometry, double stiffness,
             const std::vector<double>& lambda_tangential, double lambda_normal,
             const std::vector<double>& kd, const std::vector<double>& robust,
             double coulomb_smoothing, bool joint_friction, double dt, double force_filter_hz,
             double acceleration_filter_hz, const std::vector<double>& p_hat_tau0,
             const std::vector<double>& p_hat_n0) {
            const char* where = "CooperativeForceCore";
            const auto geo = checked(where, "geometry", geometry, 6);
            const auto lam = checked(where, "lambda_tangential", lambda_tangential, 2);
            const auto k = checked(where, "kd", kd, 3);
            const auto rob = checked(where, "robust", robust, 4);
            const auto p_tau = checked(where, "p_hat_tau0", p_hat_tau0, GIERLAK_TAU_PARAMETERS);
            const auto p_n = checked(where, "p_hat_n0", p_hat_n0, GIERLAK_N_PARAMETERS);
            CooperativeForceGains g{};
            g.d1 = geo[0], g.l1 = geo[1], g.l2 = geo[2], g.l3 = geo[3], g.d5 = geo[4];
            g.gravity = geo[5];
            g.stiffness = stiffness;
            g.lambda_tau[0] = lam[0], g.lambda_tau[1] = lam[1];
            g.lambda_n = lambda_normal;
            g.kd[0] = k[0], g.kd[1] = k[1], g.kd[2] = k[2];
            g.robust_tau = rob[0], g.robust_n = rob[1];
            g.robust_width_tau = rob[2], g.robust_width_n = rob[3];
            g.coulomb_smoothing = coulomb_smoothing;
            g.joint_friction = joint_friction;
            new (self) CooperativeForce(g, dt, force_filter_hz, acceleration_filter_hz,
                                        p_tau.data(), p_n.data());
          },
          nb::arg("geometry"), nb::arg("stiffness"), nb::arg("lambda_tangential"),
          nb::arg("lambda_normal"), nb::arg("kd"), nb::arg("robust"),
          nb::arg("coulomb_smoothing"), nb::arg("joint_friction"), nb::arg("dt"),
          nb::arg("force_filter_hz"), nb::arg("acceleration_filter_hz"), nb::arg("p_hat_tau0"),
          nb::arg("p_hat_n0"),
          "geometry (d1, l1, l2, l3, d5 [m], g [m/s^2]), K_e [N/m], Lambda_tau (2) [1/s], "
          "Lambda_n [1/s], "
          "K_D (3) [kg/s, kg/s, s], robust (K_tau, K_n [N], epsilon_tau [m/s], epsilon_n [N/s]), "
          "v_s [rad/s], friction on the Pinocchio joints, dt [s], the two filter cut-offs [Hz], "
          "p_hat_tau(0) (19), p_hat_n(0) (13).")
      .def("reset", &CooperativeForce::reset, "Filters at rest, estimates back to p_hat(0).")
      .def(
          "kinematics",
          [](const CooperativeForce& t, Vec q) {
            need("CooperativeForceCore.kinematics", "q", q, 3);
            double* c = new double[3];
            double* J = new double[9];
            t.kinematics(q.data(), c, J);
            nb::capsule own_c(c, [](void* p) noexcept { delete[] static_cast<double*>(p); });
            nb::capsule own_J(J, [](void* p) noexcept { delete[] static_cast<double*>(p); });
            return std::make_tuple(View1(c, {3}, own_c), View2(J, {3, 3}, own_J));
          },
          nb::arg("q"), "Point D (A2) and dc/dq (A3) in task axes (x, y, -z) [m, m/rad].")
      .def(
          "measure",
          [](CooperativeForce& t, Vec q_pin, Vec v_pin, Mat rotation, Vec wrench, In ref,
             In ref_d, In ref_dd, double f_end, double f_end_d, double f_end_dd,
             double w_delta) {
            const char* where = "CooperativeForceCore.measure";
            need(where, "q_pin", q_pin, 3);
            need(where, "v_pin", v_pin, 3);
            need(where, "rotation", rotation, 3, 3);
            if (wrench.size() < 3)
              fail(where, "wrench must have at least 3 values, got shape " + shape_text(wrench));
            double p[3], pd[3], pdd[3];
            first3(where, "ref", ref, p);
            first3(where, "ref_d", ref_d, pd);
            first3(where, "ref_dd", ref_dd, pdd);
            try {
              t.measure(q_pin.data(), v_pin.data(), rotation.data(), wrench.data(), p, pd, pdd,
                        f_end, f_end_d, f_end_dd, w_delta);
            } catch (const std::domain_error& e) {
              fail(where, e.what());
            }
          },
          nb::arg("q_pin"), nb::arg("v_pin"), nb::arg("rotation"), nb::arg("wrench"),
          nb::arg("ref"), nb::arg("ref_d"), nb::arg("ref_dd"), nb::arg("f_end"),
          nb::arg("f_end_d"), nb::arg("f_end_dd"), nb::arg("w_delta"),
          "Signals of one tick (5)-(14) from the joints (3,), the tool's rotation to world, the "
          "wrench in the tool frame, the path's position and rates (first 3 used) and F_end, "
          "F_end', F_end'' and the regressors (23)-(24); advances both filters once.")
      .def(
          "compute",
          [](CooperativeForce& t, double w_delta, Block A, Out b) {
            const char* where = "CooperativeForceCore.compute";
            need(where, "A", A, 3, 3);
            need(where, "b", b, 3);
            t.compute(w_delta);
            const auto r = A.stride(0), c = A.stride(1);
            for (std::size_t i = 0; i < 3; ++i) {
              for (std::size_t j = 0; j < 3; ++j) A.data()[i * r + j * c] = i == j ? 1.0 : 0.0;
              b.data()[i] = t.torque[i];
            }
          },
          nb::arg("w_delta"), nb::arg("A").noconvert(), nb::arg("b").noconvert(),
          "(17) as joint torques: A[:, tau] = I and b = T^T J^T U [N m] in place.")
      .def(
          "adapt",
          [](CooperativeForce& t, Vec gamma_tau, Vec gamma_n, double k_tau, double k_n,
             double dt, Out rate_tau, Out rate_n) {
            const char* where = "CooperativeForceCore.adapt";
            need(where, "gamma_tau", gamma_tau, GIERLAK_TAU_PARAMETERS);
            need(where, "gamma_n", gamma_n, GIERLAK_N_PARAMETERS);
            need(where, "rate_tau", rate_tau, GIERLAK_TAU_PARAMETERS);
            need(where, "rate_n", rate_n, GIERLAK_N_PARAMETERS);
            t.adapt(gamma_tau.data(), gamma_n.data(), k_tau, k_n, dt, rate_tau.data(),
                    rate_n.data());
          },
          nb::arg("gamma_tau"), nb::arg("gamma_n"), nb::arg("k_tau"), nb::arg("k_n"),
          nb::arg("dt"), nb::arg("rate_tau").noconvert(), nb::arg("rate_n").noconvert(),
          "One Euler step of (38)-(39): rates into rate_tau, rate_n, estimates += dt rates.")
      .def_prop_ro("q", [](CooperativeForce& t) { return view(t.q); }, ref, "q [rad]")
      .def_prop_ro("qd", [](CooperativeForce& t) { return view(t.qd); }, ref, "q' [rad/s]")
      .def_prop_ro("c", [](CooperativeForce& t) { return view(t.c); }, ref, "point D [m]")
      .def_prop_ro("c_dot", [](CooperativeForce& t) { return view(t.c_dot); }, ref, "[m/s]")
      .def_prop_ro(
          "jacobian", [](CooperativeForce& t) { return View2(t.jacobian, {3, 3}); }, ref,
          "dc/dq [m/rad]")
      .def_prop_ro("lam", [](CooperativeForce& t) { return view(t.lam); }, ref, "Lambda [N]")
      .def_prop_ro(
          "force", [](CooperativeForce& t) { return view(t.force); }, ref, "F_en, F_en'")
      .def_prop_ro(
          "force_ref", [](CooperativeForce& t) { return view(t.force_ref); }, ref,
          "F_end, F_end', F_end''")
      .def_prop_ro("e_tau", [](CooperativeForce& t) { return view(t.e_tau); }, ref, "(5) [m]")
      .def_prop_ro(
          "e_tau_dot", [](CooperativeForce& t) { return view(t.e_tau_dot); }, ref, "[m/s]")
      .def_prop_ro(
          "delta", [](CooperativeForce& t) { return view(t.delta); }, ref,
          "delta, delta', delta'' of (7)")
      .def_prop_ro("s", [](CooperativeForce& t) { return view(t.s); }, ref, "(9)-(10)")
      .def_prop_ro("v", [](CooperativeForce& t) { return view(t.v); }, ref, "(14)")
      .def_prop_ro("v_dot", [](CooperativeForce& t) { return view(t.v_dot); }, ref, "v'")
      .def_prop_ro("v_xyz", [](CooperativeForce& t) { return view(t.v_xyz); }, ref, "S v")
      .def_prop_ro(
          "v_dot_xyz", [](CooperativeForce& t) { return view(t.v_dot_xyz); }, ref, "S v'")
      .def_prop_ro(
          "y_tau",
          [](CooperativeForce& t) { return View2(t.y_tau, {GIERLAK_TAU_PARAMETERS, 2}); }, ref,
          "Y_tau transposed (19, 2): Y_tau = y_tau.T (a writable view)")
      .def_prop_ro("y_n", [](CooperativeForce& t) { return view(t.y_n); }, ref, "Y_n (13,)")
      .def_prop_ro(
          "p_hat_tau", [](CooperativeForce& t) { return view(t.p_hat_tau); }, ref, "(A28)")
      .def_prop_ro("p_hat_n", [](CooperativeForce& t) { return view(t.p_hat_n); }, ref, "(A29)")
      .def_prop_ro(
          "p_hat_tau0", [](CooperativeForce& t) { return view(t.p_hat_tau0); }, ref,
          "p_hat_tau(0)")
      .def_prop_ro(
          "p_hat_n0", [](CooperativeForce& t) { return view(t.p_hat_n0); }, ref, "p_hat_n(0)")
      .def_prop_ro("u_pd", [](CooperativeForce& t) { return view(t.u_pd); }, ref, "K_D s [N]")
      .def_prop_ro(
          "u_comp", [](CooperativeForce& t) { return view(t.u_comp); }, ref, "Y p_hat [N]")
      .def_prop_ro(
          "u_force", [](CooperativeForce& t) { return view(t.u_force); }, ref, "-Lambda [N]")
      .def_prop_ro(
          "u_robust", [](CooperativeForce& t) { return view(t.u_robust); }, ref, "-r [N]")
      .def_prop_ro(
          "torque", [](CooperativeForce& t) { return view(t.torque); }, ref,
          "Pinocchio joint torques [N m]")
      .def_prop_ro(
          "error", [](CooperativeForce& t) { return view(t.error); }, ref,
          "e_tau [m, m], F~_en - w_delta delta [N]");
}

}  // namespace

WBC_CORE_PART(gierlak, bind_gierlak);

}  // namespace wbc
