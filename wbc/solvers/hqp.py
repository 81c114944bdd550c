r"""Hierarchical QP: a cascade of ProxSuite QPs, one per level, in the null space of those above.

With :math:`x_{k-1}` the solution so far and :math:`Z_{k-1}` an orthonormal basis of the null
space of every equality row above (the hard ones first), level :math:`k` solves over
:math:`(y, w)`, :math:`w` the slacks of its own inequality rows,

.. math::
    \min_{y, w}\; \tfrac12 \|A_k (x_{k-1} + Z y) - b_k\|^2_{W_k} + \tfrac12 \|w\|^2_{W^{in}_k}
        + \tfrac{\epsilon}{2}\|y\|^2
    \quad \text{s.t.}\quad
    \begin{cases}
      l_h \le C_h (x_{k-1} + Z y) \le u_h & \text{(hard, every level)} \\
      \underline{c}_j \le C_j (x_{k-1} + Z y) \le \overline{c}_j & (j < k) \\
      l_k \le C_k (x_{k-1} + Z y) - w \le u_k
    \end{cases}

then :math:`x_k = x_{k-1} + Z y` and :math:`Z_k = Z_{k-1} V_\perp`, :math:`V_\perp` the right
singular vectors of :math:`A_k Z_{k-1}` with singular values below ``rank_tolerance``.
:math:`[\underline{c}_j, \overline{c}_j] = [\min(l_j, C_j x_j), \max(u_j, C_j x_j)]` keeps the
optimal violation of the inequalities above (strict priority). Working in the null space keeps
each QP small and free of the redundant equality rows that make a stacked formulation
degenerate (a level that fills the remaining freedom, or an active sliding-mode row). Each level
owns one ProxSuite workspace per null-space dimension it meets, created once and then updated
and warm-started from its previous result.

Fast path (``fast_path``, on by default): a level is first solved as the least-squares problem
of its equalities alone; when none of its inequality rows (hard, kept from above, its own) is
violated there, that point is the QP's unique optimum and ProxSuite is not called. Only a level
where a row would be violated runs its QP (``info["qp_levels"]`` counts them).

Backend (``backend``): ``proxsuite`` (default) is the cascade above; ``daqp`` solves the whole
hierarchy in one call of DAQP's hierarchical solver (:mod:`wbc.solvers.daqp_hierarchy`), which
minimises each level's violation measured row by row in unit rows (each row divided by its
norm), not the plain residual above, and ignores row weights and ``regularization``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import proxsuite
from pydantic import Field

from wbc._core import (
    hqp_assemble_level,
    hqp_equality_optimum,
    hqp_null_space,
    hqp_polish,
)
from wbc.problem import Problem
from wbc.solvers.base import SOLVERS, Solver, SolverOptions
from wbc.solvers.daqp_hierarchy import DaqpHierarchy

SOLVED = proxsuite.proxqp.QPSolverOutput.PROXQP_SOLVED
COLD_START = proxsuite.proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS  # its default


class HqpOptions(SolverOptions):
    """The backend, and its settings (ProxSuite's of each level, or DAQP's)."""

    backend: Literal["proxsuite", "daqp"] = Field(
        "proxsuite",
        description="proxsuite: a cascade of QPs, one per level; daqp: DAQP's hierarchical "
        "solver, one call (it minimises each level's violation in unit rows, each row divided by "
        "its norm; eps_abs is its primal_tol, max_iter its iteration limit)",
    )
    eps_abs: float = Field(
        1e-6, gt=0, description="absolute tolerance (the active-set polish then makes it exact)"
    )
    max_iter: int = Field(1000, gt=0)
    eps_dual_infeasibility: float = Field(1e-12, gt=0, description="ProxSuite eps_dual_inf")
    polish: bool = Field(True, description="re-solve on the active set (reproducible, exact)")
    active_dual_tolerance: float = Field(1e-9, gt=0, description="|dual| above: row active")
    relaxation: float = Field(
        1e-6, ge=0, description="widening of the kept bounds of levels above (>= eps_abs)"
    )
    rank_tolerance: float = Field(
        1e-9, gt=0, description="singular values of a level's rows below this do not constrain"
    )
    on_infeasible: Literal["stop", "relax"] = Field(
        "stop",
        description="a level whose rows cannot hold together: stop the run naming the rows, or "
        "relax them (the least violation) and go on, logging it",
    )
    fast_path: bool = Field(
        True,
        description="solve a level whose inequalities all hold at its equality-only optimum "
        "without a QP (the same optimum); ProxSuite only when one would be violated",
    )


class _LevelQP:
    """Preallocated matrices and the ProxSuite workspace of one level at one null-space size."""

    def __init__(self, nz: int, m_in: int, n_slack: int, opts: HqpOptions):
        nv = nz + n_slack
        self.nz, self.n_slack = nz, n_slack
        self.H = np.zeros((nv, nv))
        self.eps = opts.regularization  # the eps of the eps I on the null-space block
        self.g = np.zeros(nv)
        self.A = np.zeros((0, nv))
        self.b = np.zeros(0)
        self.C = np.zeros((m_in, nv))
        self.lo = np.zeros(m_in)
        self.up = np.zeros(m_in)
        self.qp = proxsuite.proxqp.dense.QP(nv, 0, m_in)
        s = self.qp.settings
        s.eps_abs = opts.eps_abs
        s.eps_rel = 0.0
        s.max_iter = opts.max_iter
        # the Hessian of a level is singular by nature (a level rarely fills the remaining
        # freedom): the default 1e-4 test for unboundedness gives false verdicts, keep it strict
        s.eps_dual_inf = opts.eps_dual_infeasibility
        s.verbose = False
        self.initialised = False
        self.last_ok = False  # the workspace holds a solution to warm-start from
        self.polish_solution = opts.polish
        self.active_tol = opts.active_dual_tolerance
        self.fast_path = opts.fast_path

    def equality_optimum(self) -> np.ndarray | None:
        """The level's optimum if no inequality row is active there, else None.

        Without inequalities the level is the regularised least-squares problem
        ``H z = -g`` (``H`` is positive definite: ``eps > 0`` on the null-space block, the
        slack weights on the slack block, whose optimum is 0). If every inequality row (the hard
        ones, those kept from the levels above and the level's own with zero slack) holds at that
        point, it is also the QP's unique optimum, and no QP needs to run. Compiled
        (``src/hqp_level.cpp``): a Cholesky factorisation of ``H``; an ``H`` that is not positive
        definite to round-off gives None (the level runs its QP).
        """
        return hqp_equality_optimum(self.H, self.g, self.C, self.lo, self.up)

    def polish(self, z: np.ndarray, dual_in: np.ndarray, tol: float) -> np.ndarray:
        """Re-solve the KKT system on ProxSuite's active set (compiled, ``src/hqp_level.cpp``).

        ProxSuite's last bits depend on where its own buffers land in memory, so two runs of the
        same scenario could differ by 1e-16 and then drift apart in the closed loop. The
        equality-constrained QP on the active set (a deterministic least-squares solve) gives the
        same optimum to round-off, bit-for-bit reproducibly, and more accurately. If the active
        set is borderline and the polished point violates a bound, ProxSuite's point is kept.

        The active rows (``dual_in`` above ``tol``: at the upper bound, below ``-tol``: at the
        lower) join the equalities ``A z = b``; the KKT system ``[H Aa^T; Aa 0]`` is solved in
        the least-squares sense, least-norm where it is singular (a complete orthogonal
        decomposition). The point is kept if it is finite, every row holds to
        ``1e-7 (1 + |C z|)`` and every equality to ``1e-7 (1 + |b|)``.
        """
        x = hqp_polish(self.H, self.g, self.A, self.b, self.C, self.lo, self.up, dual_in, tol)
        return z if x is None else x

    def solve(self) -> tuple[np.ndarray, bool, str, int]:
        """The level's solution, status and ProxSuite iterations (-1: no QP was needed)."""
        if self.fast_path:
            z = self.equality_optimum()
            if z is not None:
                return z, True, "solved", -1
        qp = self.qp
        # ProxSuite wants None, not an empty array, for an absent block
        A, b = (self.A, self.b) if self.A.shape[0] else (None, None)
        C, lo, up = (self.C, self.lo, self.up) if self.C.shape[0] else (None, None, None)
        if not self.initialised or not self.last_ok:
            # cold: first solve, or the previous result is no solution (infeasible or cut off
            # at max_iter), from which a warm start can take seconds instead of microseconds
            qp.settings.initial_guess = COLD_START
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
            if qp.results.info.status != SOLVED:  # a misleading warm start: once more, cold
                cold = proxsuite.proxqp.dense.QP(self.H.shape[0], 0, self.C.shape[0])
                cold.settings.eps_abs = qp.settings.eps_abs
                cold.settings.eps_rel = 0.0
                cold.settings.max_iter = qp.settings.max_iter
                cold.settings.eps_dual_inf = qp.settings.eps_dual_inf
                cold.settings.verbose = False
                cold.init(self.H, self.g, A, b, C, lo, up)
                cold.solve()
                if cold.results.info.status == SOLVED:
                    qp.results.x[:] = cold.results.x  # the next warm start starts from here
                    qp = cold
        info = qp.results.info
        ok = info.status == SOLVED
        self.last_ok = ok  # (a cold stand-in's x was copied into self.qp above)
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
        self._workspaces: dict[tuple[int, int], _LevelQP] = {}
        self._daqp: DaqpHierarchy | None = None
        self.reset()

    def reset(self) -> None:
        """Drop the workspaces (a new run starts cold)."""
        self._workspaces = {}
        opts = self.options
        if opts.backend == "daqp":
            self._daqp = DaqpHierarchy(opts.eps_abs, opts.max_iter, opts.on_infeasible == "relax")

    def _workspace(self, k: int, nz: int, m_in: int, n_slack: int) -> _LevelQP:
        key = (k, nz)
        ws = self._workspaces.get(key)
        if ws is None:
            ws = self._workspaces[key] = _LevelQP(nz, m_in, n_slack, self.options)
        return ws

    @staticmethod
    def least_violation(qp: _LevelQP) -> tuple[np.ndarray, np.ndarray]:
        """The level's point of least inequality violation, and each row's violation.

        Solves ``min 1/2 eps |z|^2 + 1/2 |s|^2`` subject to ``lo <= C z - s <= up`` over the
        level's variables ``z`` and one slack ``s`` per inequality row, always feasible; the
        rows with a non-zero ``s`` are the ones that cannot hold together.
        """
        nv, m = qp.H.shape[0], qp.C.shape[0]
        H = np.eye(nv + m)
        H[:nv, :nv] *= 1e-6
        C = np.hstack([qp.C, -np.eye(m)])
        diag = proxsuite.proxqp.dense.QP(nv + m, 0, m)
        diag.settings.eps_abs = 1e-7
        diag.settings.eps_rel = 0.0
        diag.settings.max_iter = 500
        diag.settings.verbose = False
        diag.init(H, np.zeros(nv + m), None, None, C, qp.lo, qp.up)
        diag.solve()
        sol = np.array(diag.results.x)
        return sol[:nv], sol[nv:]

    def _null_space(
        self, A: np.ndarray, Z: np.ndarray | None, nz: int, AZ: np.ndarray | None = None
    ) -> np.ndarray | None:
        """``Z`` restricted to the null space of ``A Z`` (orthonormal columns).

        ``Z = None`` stands for the identity (no row above constrains ``x`` yet): ``A Z`` is then
        ``A`` itself, and the products with it are skipped (they would be exact copies). ``AZ``
        is the product when the caller has it already (the level's own rows, once per tick).
        Compiled (``src/hqp_level.cpp``): the right singular vectors of ``A Z`` (a Jacobi SVD)
        whose singular values are at most ``rank_tolerance``.
        """
        if A.shape[0] == 0 or nz == 0:
            return Z
        if AZ is None:
            AZ = A if Z is None else A @ Z
        Z_next = hqp_null_space(AZ, Z, self.options.rank_tolerance)
        if Z_next is None:
            raise np.linalg.LinAlgError("SVD did not converge")  # rows that are not finite
        return Z_next

    def _solve(self, problem: Problem):
        if self._daqp is not None:
            return self._daqp.solve(problem)
        n, hard = problem.n, problem.hard
        relax = self.options.relaxation
        x = np.zeros(n)
        Z: np.ndarray | None = None  # the identity until a row constrains x
        nz = n
        if (
            hard.m_eq
        ):  # the hard equalities (dynamics): a particular solution, then their null space
            x = np.linalg.lstsq(hard.A, hard.b, rcond=None)[0]
            Z = self._null_space(hard.A, np.eye(n), n)
            nz = Z.shape[1]
        iters: list[int] = []
        held: list[str] = []  # levels whose QP failed although feasible: left at the levels above
        relaxed: list[str] = []  # levels solved at their least violation (on_infeasible: relax)
        kept_labels: list[str] = []
        kept: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []  # (C, lower, upper) above
        solved_once = False
        m_kept = 0  # inequality rows kept from the levels above
        last = len(problem.levels) - 1
        for k, lv in enumerate(problem.levels):
            lv_m_in = lv.m_in
            m_in = hard.m_in + m_kept + lv_m_in
            AZ = None  # the level's rows in the null space above, once computed
            if nz == 0:  # no freedom left: this level cannot change x
                iters.append(-1)
            else:
                qp = self._workspace(k, nz, m_in, lv_m_in)
                AZ = hqp_assemble_level(x, Z, lv.A, lv.b, lv.w_eq, lv.C, lv.lower, lv.upper,
                                        lv.w_in, [(hard.C, hard.lower, hard.upper), *kept],
                                        solved_once, qp.eps, qp.H, qp.g, qp.C, qp.lo,
                                        qp.up)  # fmt: skip
                z, ok, status, it = qp.solve()
                iters.append(it)
                if not ok and not solved_once:  # the rows may truly conflict: which ones?
                    z, slack = self.least_violation(qp)
                    labels = list(hard.in_labels) + kept_labels + list(lv.in_labels)
                    worst = np.argsort(-np.abs(slack))
                    bad = [
                        f"{labels[i] if i < len(labels) else f'row {i}'} by {abs(slack[i]):.3g}"
                        for i in worst[:6]
                        if abs(slack[i]) > 1e-6
                    ]
                    where = f"level {k + 1} ({lv.name}): {status}"
                    if bad:
                        where += "; rows that cannot hold together: " + ", ".join(bad)
                    if self.options.on_infeasible == "stop" or not bad:
                        return x, False, where, {"iterations": iters, "conflicting_rows": bad}
                    relaxed.append(where)  # the least violation, and on to the next levels
                    ok = True
                if ok:
                    x = x + (z[:nz] if Z is None else Z @ z[:nz])
                    solved_once = True
                else:
                    # y = 0 satisfies every row above by construction (their bounds were widened
                    # to hold at x), so this level is feasible: the backend's verdict is numerical.
                    # Keep the levels above exactly; this level contributes nothing this tick.
                    held.append(f"level {k + 1} ({lv.name}): {status}")
            if lv_m_in:
                cx = lv.C @ x
                kept.append(
                    (lv.C, np.minimum(lv.lower, cx) - relax, np.maximum(lv.upper, cx) + relax)
                )
                kept_labels += lv.in_labels
                m_kept += lv_m_in
            if k < last:  # the last level's null space is of no use: no level below needs it
                Z = self._null_space(lv.A, Z, nz, AZ)
                nz = n if Z is None else Z.shape[1]
        qp_levels = sum(1 for i in iters if i >= 0)
        status = "solved"
        if held:
            status += "; kept the levels above at " + ", ".join(held)
        if relaxed:
            status += "; relaxed " + ", ".join(relaxed)
        return x, True, status, {"iterations": iters, "qp_levels": qp_levels,
                                 "held_levels": held, "relaxed_levels": relaxed}  # fmt: skip
