r"""Weighted QP: one problem with the levels folded in by weights, through qpsolvers.

.. math::
    \min_{x, w}\; \sum_k \tfrac{\omega_k}{2} \left(\|A_k x - b_k\|^2_{W_k}
        + \|w_k\|^2_{W^{in}_k}\right) + \tfrac{\epsilon}{2}\|x\|^2
    \quad\text{s.t.}\quad A_h x = b_h,\; l_h \le C_h x \le u_h,\;
    l_k \le C_k x - w_k \le u_k,

with level weights :math:`\omega_k` (default :math:`1000^{L-1-k}`). Priorities only hold
approximately: a lower level can pull a higher one by a factor about
:math:`\omega_{k+1}/\omega_k`. The backend is any solver qpsolvers finds installed.
"""

from __future__ import annotations

import numpy as np
import qpsolvers
from pydantic import Field

from wbc.errors import UnknownName
from wbc.problem import Problem
from wbc.solvers.base import SOLVERS, Solver, SolverOptions


def available_backends() -> list[str]:
    """QP backends qpsolvers can use on this machine."""
    return sorted(qpsolvers.available_solvers)


class WeightedOptions(SolverOptions):
    """Backend choice."""

    backend: str = Field("daqp", description="a qpsolvers backend name (wbc list backends)")


@SOLVERS.register("weighted")
class WeightedSolver(Solver):
    """All levels in one QP, weighted; hard constraints exact."""

    name = "weighted"
    Options = WeightedOptions

    def __init__(self, options: WeightedOptions | None = None):
        super().__init__(options)
        if self.options.backend not in qpsolvers.available_solvers:
            raise UnknownName("qpsolvers backend", self.options.backend, available_backends())
        self._P: np.ndarray | None = None

    def _solve(self, problem: Problem):
        n = problem.n
        levels = problem.levels
        n_slack = sum(lv.m_in for lv in levels)
        nz = n + n_slack
        if self._P is None or self._P.shape[0] != nz:
            self._P = np.zeros((nz, nz))
            self._q = np.zeros(nz)
        P, q = self._P, self._q
        P[:] = 0.0
        q[:] = 0.0
        P[:n, :n] = self.options.regularization * np.eye(n)
        G_rows, h_rows = [], []
        hard = problem.hard
        if hard.m_in:
            Ch = np.zeros((hard.m_in, nz))
            Ch[:, :n] = hard.C
            G_rows += [Ch, -Ch]
            h_rows += [hard.upper, -hard.lower]
        s = n
        for lv in levels:
            Aw = lv.A * (lv.weight * lv.w_eq)[:, None]
            P[:n, :n] += lv.A.T @ Aw
            q[:n] -= Aw.T @ lv.b
            m = lv.m_in
            if m:
                P[s : s + m, s : s + m] = np.diag(lv.weight * lv.w_in)
                Cs = np.zeros((m, nz))
                Cs[:, :n] = lv.C
                Cs[:, s : s + m] = -np.eye(m)
                G_rows += [Cs, -Cs]
                h_rows += [lv.upper, -lv.lower]
                s += m
        if G_rows:
            G = np.vstack(G_rows)
            h = np.concatenate(h_rows)
            finite = np.isfinite(h)
            G, h = G[finite], h[finite]
        else:
            G = h = None
        A = b = None
        if hard.m_eq:
            A = np.zeros((hard.m_eq, nz))
            A[:, :n] = hard.A
            b = hard.b
        prob = qpsolvers.Problem(P, q, G if G is not None and len(h) else None,
                                 h if h is not None and len(h) else None, A, b)  # fmt: skip
        sol = qpsolvers.solve_problem(prob, solver=self.options.backend)
        if not sol.found or sol.x is None:
            return np.zeros(n), False, f"{self.options.backend}: no solution found", {}
        return np.asarray(sol.x[:n]), True, "solved", {"backend": self.options.backend}
