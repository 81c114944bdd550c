// The adaptive switching gains of Solanes 2018 (wbc.control.updaters.switching_gain), one step per tick.
//
// eq. (21), equality rows:   u_i+(k) = |u_i+(k-1) + step sign phi_i(k) sign phi_i(k-1)|, the
//   increase held back until phi_i kept its sign for `relaxation` + 1 samples (relaxation > 1);
// eq. (22), inequality rows: u_i+(k) = |u_i+(k-1) + step f_ASG|, f_ASG = 1 if the constraint was
//   violated at k-1 and still is at k (for `relaxation` steps in a row), -1 if it was violated
//   at k-1 and holds at k, else 0.
// `step` is T_s mu (or its reading in weights, wbc.control.updaters.switching_gain.weight_step).
#pragma once

#include <cstddef>
#include <cstdint>

namespace wbc {

// Eq. (21) on n rows: gains (in/out), same_run (in/out: pairs in a row with the same sign).
void equality_switching_step(const double* phi, const double* phi_prev, double* gains,
                             std::int64_t* same_run, std::size_t n, int relaxation, double step);

// Eq. (22) on n rows: violated_run (in/out: steps in a row with phi_prev > 0) is counted at
// every call; the gains (in/out) change only when `adapt` (phi(k-1) exists).
void inequality_switching_step(const double* phi, const double* phi_prev, double* gains,
                               std::int64_t* violated_run, std::size_t n, int relaxation,
                               double step, bool adapt);

}  // namespace wbc
