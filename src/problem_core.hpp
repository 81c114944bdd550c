// wbc._core.ProblemCore: a tick's problem (wbc.solvers.problem.Problem) as the compiled solvers read it,
// built once per Problem from its arrays, which it keeps alive and reads in place every tick.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <vector>

#include "problem_rows.hpp"

namespace wbc {

using RowsArray = nanobind::ndarray<const double, nanobind::c_contig, nanobind::device::cpu>;

struct ProblemCore {
  ProblemView view;
  std::vector<RowsArray> arrays;  // the Problem's arrays, held while the view points into them
};

}  // namespace wbc
