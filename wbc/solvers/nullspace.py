r"""Classical task priority: pseudoinverse and null-space recursion (Solanes 2018, eq. 7-8).

.. math::
    x_i = x_{i-1} + (A_i N_{i-1})^\dagger (b_i - A_i x_{i-1}), \qquad
    N_i = N_{i-1} - (A_i N_{i-1})^\dagger (A_i N_{i-1}),

with :math:`x_0 = 0`, :math:`N_0 = I` (for a projector :math:`N`, :math:`N (AN)^\dagger =
(AN)^\dagger`). The hard equalities (the dynamics of the torque formulation) come first.
Rows with a NaN or an infinity are refused before any SVD sees them (LAPACK would print to
stderr and return garbage): the result is a failure naming the level and the rows.
Inequality rows cannot be expressed: they are ignored and counted in ``info``; inequality
*tasks* that switch rows on and off (Solanes' sliding-mode inequalities) are equality tasks with
zero rows while inactive, and work here as in the paper.
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from wbc.problem import Problem
from wbc.solvers import linalg
from wbc.solvers.base import SOLVERS, Solver, SolverOptions


class NullspaceOptions(SolverOptions):
    """Pseudoinverse options."""

    singular_value_tolerance: float = Field(
        1e-6, gt=0, description="singular values below this (absolute) are treated as zero"
    )


def truncated_pinv(A: np.ndarray, tol: float) -> tuple[np.ndarray, int]:
    """Moore-Penrose pseudoinverse dropping singular values below ``tol``; returns (pinv, rank)."""
    U, s, Vt = linalg.svd(A, full_matrices=False)
    keep = s > tol
    rank = int(np.count_nonzero(keep))
    if rank == 0:
        return np.zeros((A.shape[1], A.shape[0])), 0
    return (Vt[:rank].T / s[:rank]) @ U[:, :rank].T, rank


@SOLVERS.register("nullspace")
class NullspaceSolver(Solver):
    """Pseudoinverse / null-space recursion over the equality rows of each level."""

    name = "nullspace"
    Options = NullspaceOptions
    enforces_inequalities = False

    def _solve(self, problem: Problem):
        n = problem.n
        tol = self.options.singular_value_tolerance
        x = np.zeros(n)
        N: np.ndarray | None = None  # the identity until a level has constrained x
        ranks = []
        groups = [(problem.hard.A, problem.hard.b, None)]
        groups += [(lv.A, lv.b, lv.w_eq) for lv in problem.levels]
        for k, (A, b, _) in enumerate(groups):  # before any SVD sees them
            if np.isfinite(A).all() and np.isfinite(b).all():
                continue
            bad = ~(np.isfinite(b) & np.isfinite(A).all(axis=1))
            if bad.any():
                name = "hard" if k == 0 else f"level {k} {problem.levels[k - 1].name!r}"
                rows = np.flatnonzero(bad).tolist()
                status = f"NaN or inf in the rows {rows[:6]} of {name} (nothing solved)"
                return np.zeros(n), False, status, {"non_finite_rows": {name: rows}}
        last = len(groups) - 1
        for i, (A, b, w) in enumerate(groups):
            if A.shape[0] == 0:
                ranks.append(0)
                continue
            if w is not None and (w != 1.0).any():
                sw = np.sqrt(w)
                A, b = A * sw[:, None], b * sw
            AN = A if N is None else A @ N  # A I is A, exactly
            P, rank = truncated_pinv(AN, tol)
            ranks.append(rank)
            if rank == 0:
                continue
            x = x + P @ (b - A @ x)
            if i < last:  # the last level's projector is not needed
                N = (np.eye(n) if N is None else N) - P @ AN
        ignored = problem.hard.m_in + sum(lv.m_in for lv in problem.levels)
        return x, True, "solved", {"ranks": ranks, "ignored_inequality_rows": ignored}
