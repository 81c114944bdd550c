r"""Weighted QP: one problem with the levels folded in by weights, through qpsolvers.

.. math::
    \min_{x, w}\; \sum_k \tfrac{\omega_k}{2} \left(\|A_k x - b_k\|^2_{W_k}
        + \|w_k\|^2_{W^{in}_k}\right) + \tfrac{\epsilon}{2}\|x\|^2
    \quad\text{s.t.}\quad A_h x = b_h,\; l_h \le C_h x \le u_h,\;
    l_k \le C_k x - w_k \le u_k,

with level weights :math:`\omega_k` (default :math:`1000^{L-1-k}`). Priorities only hold
approximately: a lower level can pull a higher one by a factor about
:math:`\omega_{k+1}/\omega_k`.

Backend (``backend``): ``compiled`` (default) is ProxSuite's dense QP inside the compiled core
(``src/weighted_qp.cpp``, ``wbc._core.WeightedCore``: one call per tick, warm-started from the
previous tick, then polished on its active set, so the optimum is exact and reproducible); any
other name is a solver qpsolvers finds installed (``wbc list backends``), called from Python.
"""

from __future__ import annotations

import numpy as np
import qpsolvers
from pydantic import Field

from wbc._core import WeightedCore
from wbc.core.errors import UnknownName
from wbc.solvers.base import SOLVERS, Solver, SolverOptions
from wbc.solvers.problem import Problem

COMPILED = "compiled"
"""The backend inside the compiled core (ProxSuite's dense QP, polished on its active set)."""


def available_backends() -> list[str]:
    """The compiled backend, then the QP backends qpsolvers can use on this machine."""
    return [COMPILED, *sorted(qpsolvers.available_solvers)]


class WeightedOptions(SolverOptions):
    """Backend choice, and the compiled backend's settings."""

    backend: str = Field(
        COMPILED,
        description="compiled (ProxSuite's dense QP in the compiled core, polished on its active "
        "set) or a qpsolvers backend name (wbc list backends)",
    )
    eps_abs: float = Field(1e-6, gt=0, description="compiled: ProxSuite's absolute tolerance")
    max_iter: int = Field(1000, gt=0, description="compiled: ProxSuite's iteration limit")
    polish: bool = Field(True, description="compiled: re-solve on the active set (exact)")
    active_dual_tolerance: float = Field(
        1e-9, gt=0, description="compiled: |dual| above this: the row is active"
    )


@SOLVERS.register("weighted")
class WeightedSolver(Solver):
    """All levels in one QP, weighted; hard constraints exact."""

    name = "weighted"
    Options = WeightedOptions
    options: WeightedOptions

    def __init__(self, options: WeightedOptions | None = None):
        super().__init__(options)
        opts = self.options
        if opts.backend != COMPILED and opts.backend not in qpsolvers.available_solvers:
            raise UnknownName("qpsolvers backend", opts.backend, available_backends())
        self._P: np.ndarray | None = None
        self._core: WeightedCore | None = None
        self.reset()

    def reset(self) -> None:
        """Forget the warm start (a new run starts cold)."""
        opts = self.options
        if opts.backend == COMPILED:
            self._core = WeightedCore(
                eps_abs=opts.eps_abs,
                max_iter=opts.max_iter,
                eps_dual_infeasibility=1e-12,
                polish=opts.polish,
                active_dual_tolerance=opts.active_dual_tolerance,
                regularization=opts.regularization,
            )

    def _solve(self, problem: Problem):
        n = problem.n
        if self._core is not None:  # one compiled call
            out = self._core.solve(problem.core())
            if not out[n]:
                return out[:n], False, f"{COMPILED}: {self._core.status}", {}
            return out[:n], True, "solved", {"backend": COMPILED, "iterations": [int(out[n + 1])]}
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
        G_rows: list[np.ndarray] = []
        h_rows: list[np.ndarray] = []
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
        G: np.ndarray | None = None
        h: np.ndarray | None = None
        if G_rows:
            G = np.vstack(G_rows)
            h = np.concatenate(h_rows)
            finite = np.isfinite(h)
            G, h = G[finite], h[finite]
            if not len(h):  # every bound infinite: no inequality rows
                G = h = None
        A = b = None
        if hard.m_eq:
            A = np.zeros((hard.m_eq, nz))
            A[:, :n] = hard.A
            b = hard.b
        prob = qpsolvers.Problem(P, q, G, h, A, b)
        sol = qpsolvers.solve_problem(prob, solver=self.options.backend)
        if not sol.found or sol.x is None:
            return np.zeros(n), False, f"{self.options.backend}: no solution found", {}
        return np.asarray(sol.x[:n]), True, "solved", {"backend": self.options.backend}
