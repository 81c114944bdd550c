r"""Hierarchical QP: a cascade of dense ProxSuite QPs, one per level.

Level :math:`k` solves, over :math:`(x, w)` with slacks :math:`w` for its own inequality rows,

.. math::
    \min_{x, w}\; \tfrac12 \|A_k x - b_k\|^2_{W_k} + \tfrac12 \|w\|^2_{W^{in}_k}
        + \tfrac{\epsilon}{2}\|x\|^2
    \quad \text{s.t.}\quad
    \begin{cases}
      A_h x = b_h,\; l_h \le C_h x \le u_h & \text{(hard, every level)} \\
      A_j x = A_j x_j^*,\; \underline{c}_j \le C_j x \le \overline{c}_j & (j < k) \\
      l_k \le C_k x - w \le u_k
    \end{cases}

where :math:`x_j^*` is the solution of level :math:`j` and
:math:`[\underline{c}_j, \overline{c}_j] = [\min(l_j, C_j x_j^*), \max(u_j, C_j x_j^*)]`
keeps the optimal violation of the inequalities above (strict priority). Each level owns one
ProxSuite workspace created on the first tick and then updated (``update``, not ``init``) and
warm-started from its previous result.
"""

from __future__ import annotations

import numpy as np
import proxsuite
from pydantic import Field

from wbc.solvers.base import SOLVERS, Solver, SolverOptions
from wbc.stack import Problem

SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED


class HqpOptions(SolverOptions):
    """ProxSuite settings of each level."""

    eps_abs: float = Field(1e-9, gt=0, description="absolute tolerance")
    max_iter: int = Field(1000, gt=0)
    eps_dual_infeasibility: float = Field(1e-12, gt=0, description="ProxSuite eps_dual_inf")
    polish: bool = Field(True, description="re-solve on the active set (reproducible, exact)")
    active_dual_tolerance: float = Field(1e-9, gt=0, description="|dual| above: row active")
    relaxation: float = Field(1e-9, ge=0, description="widening of the kept bounds of levels above")


class _LevelQP:
    """Preallocated matrices and the ProxSuite workspace of one cascade level."""

    def __init__(self, n: int, m_eq: int, m_in: int, n_slack: int, opts: HqpOptions):
        nv = n + n_slack
        self.n, self.n_slack = n, n_slack
        self.H = np.zeros((nv, nv))
        self.g = np.zeros(nv)
        self.A = np.zeros((m_eq, nv))
        self.b = np.zeros(m_eq)
        self.C = np.zeros((m_in, nv))
        self.lo = np.zeros(m_in)
        self.up = np.zeros(m_in)
        self.qp = proxsuite.proxqp.dense.QP(nv, m_eq, m_in)
        s = self.qp.settings
        s.eps_abs = opts.eps_abs
        s.eps_rel = 0.0
        s.max_iter = opts.max_iter
        # the Hessian of a level is singular by nature (a level rarely fills the remaining
        # freedom): the default 1e-4 test for unboundedness gives false verdicts, keep it strict
        s.eps_dual_inf = opts.eps_dual_infeasibility
        s.verbose = False
        self.initialised = False
        self.polish_solution = opts.polish
        self.active_tol = opts.active_dual_tolerance

    def polish(self, z: np.ndarray, dual_in: np.ndarray, tol: float) -> np.ndarray:
        """Re-solve the KKT system on ProxSuite's active set with numpy.

        ProxSuite's last bits depend on where its own buffers land in memory, so two runs of the
        same scenario could differ by 1e-16 and then drift apart in the closed loop. The
        equality-constrained QP on the active set (a deterministic least-squares solve) gives the
        same optimum to round-off, bit-for-bit reproducibly, and more accurately. If the active
        set is borderline and the polished point violates a bound, ProxSuite's point is kept.
        """
        upper = dual_in > tol
        lower = dual_in < -tol
        act = upper | lower
        rows = [self.A, self.C[act]]
        rhs = [self.b, np.where(upper[act], self.up[act], self.lo[act])]
        Aa = np.vstack(rows)
        ba = np.concatenate(rhs)
        nz, m = self.H.shape[0], Aa.shape[0]
        K = np.zeros((nz + m, nz + m))
        K[:nz, :nz] = self.H
        K[:nz, nz:] = Aa.T
        K[nz:, :nz] = Aa
        sol = np.linalg.lstsq(K, np.concatenate([-self.g, ba]), rcond=None)[0]
        x = sol[:nz]
        if self.C.shape[0]:
            cx = self.C @ x
            slack = 1e-7 * (1.0 + np.abs(cx))
            if np.any(cx > self.up + slack) or np.any(cx < self.lo - slack):
                return z
        if self.A.shape[0] and np.any(np.abs(self.A @ x - self.b) > 1e-7 * (1 + np.abs(self.b))):
            return z
        return x

    def solve(self) -> tuple[np.ndarray, bool, str, int]:
        qp = self.qp
        # ProxSuite wants None, not an empty array, for an absent block
        A, b = (self.A, self.b) if self.A.shape[0] else (None, None)
        C, lo, up = (self.C, self.lo, self.up) if self.C.shape[0] else (None, None, None)
        if not self.initialised:
            qp.init(self.H, self.g, A, b, C, lo, up)
            qp.solve()
            # warm starting is only valid once a previous result exists (ProxSuite crashes else)
            qp.settings.initial_guess = (
                proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            )
            self.initialised = True
        else:
            qp.update(self.H, self.g, A, b, C, lo, up)
            qp.solve()
        info = qp.results.info
        ok = info.status == SOLVED
        x = qp.results.x.copy()
        if ok and self.polish_solution:
            dual = qp.results.z if self.C.shape[0] else np.zeros(0)
            x = self.polish(x, np.asarray(dual), self.active_tol)
        return x, ok, str(info.status).split(".")[-1], info.iter


@SOLVERS.register("hqp")
class HqpSolver(Solver):
    """Strict priorities with real inequalities at their own level (ProxSuite, dense)."""

    name = "hqp"
    Options = HqpOptions

    def __init__(self, options: HqpOptions | None = None):
        super().__init__(options)
        self._levels: list[_LevelQP] | None = None

    def reset(self) -> None:
        """Drop the workspaces (a new run starts cold)."""
        self._levels = None

    def _allocate(self, problem: Problem) -> list[_LevelQP]:
        hard = problem.hard
        out = []
        m_eq_above, m_in_above = 0, 0
        for lv in problem.levels:
            m_eq = hard.m_eq + m_eq_above
            m_in = hard.m_in + m_in_above + lv.m_in
            out.append(_LevelQP(problem.n, m_eq, m_in, lv.m_in, self.options))
            m_eq_above += lv.m_eq
            m_in_above += lv.m_in
        return out

    def _solve(self, problem: Problem):
        if self._levels is None:
            self._levels = self._allocate(problem)
        n, hard, eps = problem.n, problem.hard, self.options.regularization
        relax = self.options.relaxation
        x = np.zeros(n)
        iters: list[int] = []
        self._achieved_eq: list[np.ndarray] = []
        self._kept_bounds: list[tuple[np.ndarray, np.ndarray]] = []
        for k, (lv, qp) in enumerate(zip(problem.levels, self._levels, strict=True)):
            # objective
            Aw = lv.A * lv.w_eq[:, None]
            qp.H[:n, :n] = lv.A.T @ Aw
            qp.H[:n, :n] += eps * np.eye(n)
            qp.g[:n] = -(Aw.T @ lv.b)
            if qp.n_slack:
                qp.H[n:, n:] = np.diag(lv.w_in)
            # equalities: hard, then the levels above at their achieved values
            r = hard.m_eq
            qp.A[:r, :n] = hard.A
            qp.b[:r] = hard.b
            for j in range(k):
                above = problem.levels[j]
                m = above.m_eq
                qp.A[r : r + m, :n] = above.A
                qp.b[r : r + m] = self._achieved_eq[j]
                r += m
            # inequalities: hard, levels above (kept violation), this level with slacks
            r = hard.m_in
            qp.C[:r, :n] = hard.C
            qp.lo[:r] = hard.lower
            qp.up[:r] = hard.upper
            for j in range(k):
                above = problem.levels[j]
                m = above.m_in
                lo_j, up_j = self._kept_bounds[j]
                qp.C[r : r + m, :n] = above.C
                qp.lo[r : r + m] = lo_j
                qp.up[r : r + m] = up_j
                r += m
            if qp.n_slack:
                m = lv.m_in
                qp.C[r : r + m, :n] = lv.C
                qp.C[r : r + m, n:] = -np.eye(m)
                qp.lo[r : r + m] = lv.lower
                qp.up[r : r + m] = lv.upper
            z, ok, status, it = qp.solve()
            iters.append(it)
            if not ok:
                return x, False, f"level {k + 1} ({lv.name}): {status}", {"iterations": iters}
            x = z[:n].copy()
            self._achieved_eq.append(lv.A @ x)
            if lv.m_in:
                cx = lv.C @ x
                self._kept_bounds.append(
                    (np.minimum(lv.lower, cx) - relax, np.maximum(lv.upper, cx) + relax)
                )
            else:
                self._kept_bounds.append((np.zeros(0), np.zeros(0)))
        return x, True, "solved", {"iterations": iters}
