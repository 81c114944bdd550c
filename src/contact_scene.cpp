// Evaluation of the contact's scene (contact_scene.hpp); the per-step inputs are gathered as
// wbc.sim.contact.ContactModel.compute did.
#include "contact_scene.hpp"

#include <cmath>
#include <stdexcept>

#include "contact_law.hpp"

namespace wbc {

namespace {

// Whether an obstacle exists at t [s]: appear_at <= t < disappear_at (NaN: no bound).
bool present(double t, double appear_at, double disappear_at) {
  return (std::isnan(appear_at) || t >= appear_at) && (std::isnan(disappear_at) || t < disappear_at);
}

}  // namespace

void size_state(const ContactScene& scene, ContactState& cs) {
  const std::size_t n_all = scene.weights.size();
  if (scene.points.size() != 3 * n_all || scene.n_face > n_all)
    throw std::invalid_argument("contact scene: points must be (N + M, 3) with N <= N + M");
  cs.X.assign(6 * n_all, 0.0);
  cs.F.assign(3 * n_all, 0.0);
  cs.pen.assign(scene.n_face, 0.0);
  cs.coef.assign(scene.n_face, 0.0);
  cs.touched.assign(scene.obstacles.size() / contact::OBSTACLE_COLUMNS, 0);
}

void evaluate_scene(ContactScene& s, double t, const double* R_tool, const double* p_tool,
                    const double* v_tool, const double* w_tool, ContactState& cs) {
  double v_sw[3], w_sw[3];
  s.surface.state(t, cs.R_sw, cs.p_sw, v_sw, w_sw);
  double k_base = s.k_base;
  if (!s.k_schedule.empty()) {
    double rate;
    s.k_schedule.value_and_rate(t, &k_base, &rate);
  }
  for (const TimedObstacle& ob : s.timed) {
    double* row = &s.obstacles[ob.row * contact::OBSTACLE_COLUMNS];
    if (!present(t, ob.appear_at, ob.disappear_at)) {
      row[contact::O_ON] = 0.0;
      continue;
    }
    row[contact::O_ON] = 1.0;
    if (!ob.center.empty()) {
      double xy[2], rate[2];
      ob.center.value_and_rate(t, xy, rate);
      row[contact::O_CX] = xy[0];
      row[contact::O_CY] = xy[1];
      row[contact::O_VX] = rate[0];
      row[contact::O_VY] = rate[1];
    }
  }
  const contact::StepInputs in{R_tool,
                               p_tool,
                               v_tool,
                               w_tool,
                               cs.R_sw,
                               cs.p_sw,
                               v_sw,
                               w_sw,
                               s.points.data(),
                               s.weights.data(),
                               s.weights.size(),
                               s.n_face,
                               s.ball_center,
                               s.ball_radius,
                               k_base,
                               s.k_sheet,
                               s.damping,
                               s.mu,
                               s.v_eps,
                               {s.defects.data(), s.defects.size() / contact::DEFECT_COLUMNS},
                               {s.regions.data(), s.regions.size() / contact::REGION_COLUMNS},
                               {s.obstacles.data(), s.obstacles.size() / contact::OBSTACLE_COLUMNS},
                               s.side_reach};
  const contact::StepOutputs out{cs.X.data(),        cs.F.data(),
                                 cs.pen.data(),      cs.coef.data(),
                                 cs.wrench_tool,     cs.wrench_world,
                                 reinterpret_cast<bool*>(cs.touched.data())};
  const contact::StepTotals totals = contact::contact_step(in, out);
  cs.elastic_energy = totals.elastic_energy;
  cs.force_normal = totals.force_normal;
  cs.n_touched = totals.n_touched;
}

}  // namespace wbc
