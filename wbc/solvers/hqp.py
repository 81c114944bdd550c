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
and warm-started from its previous result. The cascade is compiled (``src/hqp_cascade.cpp``,
``wbc._core.HqpCascadeCore``: one call per tick, ProxSuite's dense QP through its C++ API).

Fast path (``fast_path``, on by default): a level is first solved as the least-squares problem
of its equalities alone; when none of its inequality rows (hard, kept from above, its own) is
violated there, that point is the QP's unique optimum and ProxSuite is not called. Only a level
where a row would be violated runs its QP (``info["qp_levels"]`` counts them).

Polish (``polish``, on by default): a solved QP's point is re-solved exactly on the active set its
duals name, the KKT system of the level with those rows held at their bounds. ProxSuite's duals
are only as fine as ``eps_abs``: on a degenerate level (a flat direction that only the
regularisation fixes) they can name a row that does not bind or miss one that does, so the
polish takes steps of a primal-dual active-set method from that guess: a held row whose
multiplier has the wrong sign is let go, a row the point violates is held, until neither is left
(``src/hqp_level.cpp``). The point is then the level's exact optimum and does not depend on
ProxSuite's last bits (runs are reproducible) nor on its warm start.

Backend (``backend``): ``proxsuite`` (default) is the cascade above; ``daqp`` solves the whole
hierarchy in one call of DAQP's hierarchical solver (:mod:`wbc.solvers.daqp_hierarchy`), which
minimises each level's violation measured row by row in unit rows (each row divided by its
norm), not the plain residual above, and ignores row weights and ``regularization``.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Literal

import numpy as np
from pydantic import Field

from wbc._core import HqpCascadeCore
from wbc.solvers.base import SOLVERS, Solver, SolverOptions
from wbc.solvers.daqp_hierarchy import DaqpHierarchy
from wbc.solvers.problem import Problem


class LevelOutcome(IntEnum):
    """What the cascade did at one level (``src/hqp_cascade.hpp``)."""

    NO_FREEDOM = 0  # no freedom left: the level cannot change x
    FAST_PATH = 1  # solved by its equalities alone, no QP
    QP = 2  # solved by its QP
    HELD = 3  # its QP failed although feasible: x left at the levels above
    RELAXED = 4  # its rows could not hold together: their least violation (on_infeasible relax)
    FAILED = 5  # its rows could not hold together: the solve stops there


VIOLATED_ROW = 1e-6
"""A row whose violation at the least violation is above this [task unit] cannot hold."""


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
    polish: bool = Field(
        True, description="re-solve exactly on the active set, corrected by active-set steps"
    )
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


@SOLVERS.register("hqp")
class HqpSolver(Solver):
    """Strict priorities with real inequalities at their own level (ProxSuite, dense)."""

    name = "hqp"
    Options = HqpOptions
    options: HqpOptions

    def __init__(self, options: HqpOptions | None = None):
        super().__init__(options)
        self._cascade: HqpCascadeCore | None = None
        self._daqp: DaqpHierarchy | None = None
        self.reset()

    def reset(self) -> None:
        """Drop the workspaces (a new run starts cold)."""
        opts = self.options
        if opts.backend == "daqp":
            self._daqp = DaqpHierarchy(opts.eps_abs, opts.max_iter, opts.on_infeasible == "relax")
            return
        self._cascade = HqpCascadeCore(
            eps_abs=opts.eps_abs,
            max_iter=opts.max_iter,
            eps_dual_infeasibility=opts.eps_dual_infeasibility,
            polish=opts.polish,
            active_dual_tolerance=opts.active_dual_tolerance,
            relaxation=opts.relaxation,
            rank_tolerance=opts.rank_tolerance,
            relax_infeasible=opts.on_infeasible == "relax",
            fast_path=opts.fast_path,
            regularization=opts.regularization,
        )

    def _solve(self, problem: Problem):
        if self._daqp is not None:
            return self._daqp.solve(problem)
        cascade, n = self._cascade, problem.n
        assert cascade is not None  # reset() built it when the backend is not daqp
        out = cascade.solve(problem.core())  # one compiled call: every level
        x, ok = out[:n], bool(out[n])
        reports = out[n + 1 :].reshape(-1, 2).astype(int).tolist()
        iters = [it for _, it in reports]
        held: list[str] = []  # levels whose QP failed although feasible: left at the levels above
        relaxed: list[str] = []  # levels solved at their least violation (on_infeasible: relax)
        for k, (outcome, _) in enumerate(reports):
            if outcome < LevelOutcome.HELD:
                continue
            lv = problem.levels[k]
            where = f"level {k + 1} ({lv.name}): {cascade.status(k)}"
            if outcome == LevelOutcome.HELD:
                held.append(where)
                continue
            bad = self._conflicting_rows(problem, k, cascade.slack(k))
            if bad:
                where += "; rows that cannot hold together: " + ", ".join(bad)
            if outcome == LevelOutcome.FAILED:
                return x, False, where, {"iterations": iters, "conflicting_rows": bad}
            relaxed.append(where)
        qp_levels = sum(1 for i in iters if i >= 0)
        status = "solved"
        if held:
            status += "; kept the levels above at " + ", ".join(held)
        if relaxed:
            status += "; relaxed " + ", ".join(relaxed)
        return x, ok, status, {"iterations": iters, "qp_levels": qp_levels,
                               "held_levels": held, "relaxed_levels": relaxed}  # fmt: skip

    @staticmethod
    def _conflicting_rows(problem: Problem, k: int, slack: np.ndarray) -> list[str]:
        """The rows of level ``k``'s QP most violated at its least violation, with how much.

        Its inequality rows are the hard ones, those kept from the levels above, then its own.
        """
        labels = list(problem.hard.in_labels)
        for lv in problem.levels[: k + 1]:
            labels += lv.in_labels
        worst = np.argsort(-np.abs(slack))
        return [
            f"{labels[i] if i < len(labels) else f'row {i}'} by {abs(slack[i]):.3g}"
            for i in worst[:6]
            if abs(slack[i]) > VIOLATED_ROW
        ]
