r"""Classical task priority: pseudoinverse and null-space recursion (Solanes 2018, eq. 7-8).

.. math::
    x_i = x_{i-1} + (A_i N_{i-1})^\dagger (b_i - A_i x_{i-1}), \qquad
    N_i = N_{i-1} - (A_i N_{i-1})^\dagger (A_i N_{i-1}),

with :math:`x_0 = 0`, :math:`N_0 = I` (for a projector :math:`N`, :math:`N (AN)^\dagger =
(AN)^\dagger`). The hard equalities (the dynamics of the torque formulation) come first; a
level's rows are weighted by :math:`\sqrt{w}`. Each pseudoinverse is truncated: singular values
:math:`s \le` ``singular_value_tolerance`` are dropped, and the number kept is the level's rank
(``info["ranks"]``). The recursion is compiled (``src/nullspace.cpp``, ``wbc._core.NullspaceCore``:
one call per tick, its SVDs one-sided Jacobi sweeps without LAPACK, its buffers kept between
ticks). Rows with a NaN or an infinity are refused before any SVD sees them: the result is a
failure naming the level and the rows.
Inequality rows cannot be expressed: they are ignored and counted in ``info``; inequality
*tasks* that switch rows on and off (Solanes' sliding-mode inequalities) are equality tasks with
zero rows while inactive, and work here as in the paper.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from wbc._core import NullspaceCore
from wbc.solvers.base import SOLVERS, Solver, SolverOptions
from wbc.solvers.problem import Problem


class NullspaceOptions(SolverOptions):
    """Pseudoinverse options."""

    singular_value_tolerance: float = Field(
        1e-6, gt=0, description="singular values below this (absolute) are treated as zero"
    )


@SOLVERS.register("nullspace")
class NullspaceSolver(Solver):
    """Pseudoinverse / null-space recursion over the equality rows of each level."""

    name = "nullspace"
    Options = NullspaceOptions
    options: NullspaceOptions
    enforces_inequalities = False

    def __init__(self, options: NullspaceOptions | None = None):
        super().__init__(options)
        self._core: NullspaceCore | None = None  # built for the problem's n on first use

    def _solve(self, problem: Problem):
        n = problem.n
        if self._core is None or self._core.n != n:
            self._core = NullspaceCore(n, self.options.singular_value_tolerance)
        groups: list[tuple[np.ndarray, np.ndarray, np.ndarray | None]] = [
            (problem.hard.A, problem.hard.b, None)  # the hard rows first, unweighted
        ]
        groups += [(lv.A, lv.b, lv.w_eq) for lv in problem.levels]
        x = np.zeros(n)
        ranks, non_finite = self._core.solve(groups, x)
        if non_finite is not None:  # refused before any SVD
            k, rows = non_finite
            name = "hard" if k == 0 else f"level {k} {problem.levels[k - 1].name!r}"
            status = f"NaN or inf in the rows {rows[:6]} of {name} (nothing solved)"
            return x, False, status, {"non_finite_rows": {name: rows}}
        ignored = problem.hard.m_in + sum(lv.m_in for lv in problem.levels)
        return x, True, "solved", {"ranks": ranks, "ignored_inequality_rows": ignored}
