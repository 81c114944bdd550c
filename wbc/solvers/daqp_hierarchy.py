r"""The ``hqp`` backend ``daqp``: the whole hierarchy in one call of DAQP's hierarchical solver.

The rows of one tick are stacked into one matrix, the hard rows first, then each level's
equalities and inequalities, and :func:`daqp.solve` is called once with ``break_points`` (the
index one past each group's last row). With :math:`\hat a_i = a_i / \|a_i\|` and
:math:`\hat b_i = b_i / \|a_i\|` (the same for the bounds) the unit rows, DAQP solves

.. math::
    \text{hard rows: } A_h x = b_h,\; l_h \le C_h x \le u_h \text{ (constraints)}, \qquad
    \text{level } k:\; \min_{x, s_k} \|s_k\|^2 \;\text{s.t.}\;
    \begin{cases}
      \hat A_k x - \hat b_k = s^{eq}_k \\
      \hat l_k - s^{in}_k \le \hat C_k x \le \hat u_k + s^{in}_k
    \end{cases}

level after level, each keeping the violations found for the levels above (strict priority),
and of the points left it returns the one of least :math:`\|x\|` (its least-distance form, a
Hessian :math:`I`). Rows are held to DAQP's ``primal_tol`` in those unit measures.

How this differs from the ProxSuite cascade (:mod:`wbc.solvers.hqp`):

- **Normalisation.** The cascade minimises the plain residual :math:`\|A_k x - b_k\|^2_{W_k}`
  (and :math:`\|w\|^2_{W^{in}_k}` for its inequality slacks); DAQP the violation of each row
  divided by the row's norm. Both agree where a level can be met; where it cannot, they choose
  different compromises: at the first such level DAQP's plain residual is the larger, its
  residual in unit rows the smaller, and the levels below follow from different points. Row weights
  (``w_eq``, ``w_in``: a task's ``weight``) scale a row and its target together, so DAQP does
  not see them.
- **Regularisation.** The cascade adds :math:`\tfrac{\epsilon}{2}\|y\|^2` (``regularization``)
  to each level's step, which leaves a level whose rows have small singular values
  :math:`\sigma` met only to about :math:`\epsilon / \sigma^2` of its target; DAQP has no such
  term: its least :math:`\|x\|` picks among the optima, what :math:`\epsilon \to 0` selects.
  (Its internal soft-row weight ``rho_soft`` is left at DAQP's default.)
- **Tolerance.** ``eps_abs`` is DAQP's ``primal_tol`` and ``max_iter`` its ``iter_limit`` (for
  the whole hierarchy); the cascade's active-set polish has no counterpart, so a level that can
  be met keeps a residual up to that tolerance.

A failed call (exit flag < 0, or 3: DAQP stopped at a level whose solve failed) is treated
as the cascade treats a failed level. If the hard rows hold at DAQP's point (flag 3), the levels
above are kept and the solve is reported solved. Otherwise it is diagnosed by solving again with
the hard rows as the first soft level: hard rows that cannot hold together are named as the
cascade names them, and the solve fails (with ``on_infeasible: relax``, that least violation
is the answer instead); if they can hold, the solve fails with DAQP's exit flag.
"""

from __future__ import annotations

from dataclasses import dataclass

import daqp
import numpy as np

from wbc.solvers.problem import LevelRows, Problem

EQUALITY, INEQUALITY = 5, 0  # DAQP's sense of a row: an equality, a (two-sided) inequality
EXIT_FLAGS = {
    1: "optimal",
    2: "optimal (soft rows violated)",
    3: "stopped at a level whose solve failed",
    -1: "infeasible",
    -2: "cycling",
    -3: "unbounded",
    -4: "iteration limit",
    -5: "non-convex",
    -6: "overdetermined equalities",
    -7: "time limit",
    -8: "unsupported problem",
}
"""DAQP's exit flags (its ``constants.h``; 3 is its hierarchical solver's own)."""
HELD_ROW_TOLERANCE = 10.0  # [-] a hard row holds if its unit violation is below this * primal_tol


def exit_text(flag: int) -> str:
    """``"infeasible (exit flag -1)"``: DAQP's exit flag with its meaning."""
    return f"{EXIT_FLAGS.get(flag, 'unknown')} (exit flag {flag})"


@dataclass
class StackedRows:
    """The rows of one tick as :func:`daqp.solve` reads them, allocated once per shape.

    Attributes:
        A: every row, the hard rows first, then each level's equalities and inequalities.
        upper, lower: their bounds (``b`` twice for an equality row).
        sense: :data:`EQUALITY` or :data:`INEQUALITY` per row.
        break_points: one past the last row of the hard group, then of each level.
        groups: per group (hard, then the levels), its equality and inequality row slices.
    """

    A: np.ndarray
    upper: np.ndarray
    lower: np.ndarray
    sense: np.ndarray
    break_points: np.ndarray
    groups: list[tuple[slice, slice]]

    @classmethod
    def allocate(cls, problem: Problem) -> StackedRows:
        """Room for the rows of ``problem``, with the senses and break points filled in."""
        groups, ends, r = [], [], 0
        for rows in (problem.hard, *problem.levels):
            eq = slice(r, r + rows.m_eq)
            ineq = slice(eq.stop, eq.stop + rows.m_in)
            groups.append((eq, ineq))
            r = ineq.stop
            ends.append(r)
        sense = np.full(r, INEQUALITY, dtype=np.int32)
        for eq, _ in groups:
            sense[eq] = EQUALITY
        return cls(
            A=np.zeros((r, problem.n)),
            upper=np.zeros(r),
            lower=np.zeros(r),
            sense=sense,
            break_points=np.array(ends, dtype=np.int32),
            groups=groups,
        )

    def fits(self, problem: Problem) -> bool:
        """Whether the row counts of ``problem`` are those this was allocated for."""
        counts = [(eq.stop - eq.start, ineq.stop - ineq.start) for eq, ineq in self.groups]
        wanted = [(rows.m_eq, rows.m_in) for rows in (problem.hard, *problem.levels)]
        return self.A.shape[1] == problem.n and counts == wanted

    def fill(self, problem: Problem) -> None:
        """Copy the rows and bounds of this tick."""
        for (eq, ineq), rows in zip(self.groups, (problem.hard, *problem.levels), strict=True):
            self.A[eq] = rows.A
            self.upper[eq] = rows.b
            self.lower[eq] = rows.b
            self.A[ineq] = rows.C
            self.upper[ineq] = rows.upper
            self.lower[ineq] = rows.lower


def hard_row_violations(hard: LevelRows, x: np.ndarray, tol: float) -> list[tuple[str, float]]:
    """The hard rows violated at ``x`` by more than ``tol`` in unit measure, worst first.

    Returns ``(label, violation)`` pairs, the violation in the row's own unit; an equality row
    is labelled ``hard equality row i`` (the formulation's rows have no task label).
    """
    eq_labels = [f"hard equality row {i}" for i in range(hard.m_eq)]
    in_labels = list(hard.in_labels)
    in_labels += [f"hard row {i}" for i in range(len(in_labels), hard.m_in)]
    cx = hard.C @ x
    violation = np.concatenate(
        [np.abs(hard.A @ x - hard.b), np.maximum(0.0, np.maximum(cx - hard.upper, hard.lower - cx))]
    )
    norms = np.concatenate([np.linalg.norm(hard.A, axis=1), np.linalg.norm(hard.C, axis=1)])
    unit = np.divide(violation, norms, out=np.zeros_like(violation), where=norms > 0)
    worst = np.argsort(-unit)
    labels = eq_labels + in_labels
    return [(labels[i], float(violation[i])) for i in worst if unit[i] > tol]


class DaqpHierarchy:
    """One DAQP call per tick for the whole stack; the stacked rows are kept between ticks.

    Args:
        primal_tol: DAQP's ``primal_tol``: a row holds if its unit violation is below it.
        iter_limit: DAQP's ``iter_limit`` over the whole hierarchy.
        relax: with hard rows that cannot hold together, return their least violation (and the
            levels' optima under it) instead of failing.
    """

    def __init__(self, primal_tol: float, iter_limit: int, relax: bool):
        self.primal_tol = primal_tol
        self.iter_limit = iter_limit
        self.relax = relax
        self._rows: StackedRows | None = None

    def _call(self, rows: StackedRows, break_points: np.ndarray) -> tuple[np.ndarray, int, int]:
        x, _, flag, info = daqp.solve(
            None,  # the least-distance form: a Hessian I, no linear term
            None,
            rows.A,
            rows.upper,
            rows.lower,
            rows.sense,
            break_points=break_points,
            primal_tol=self.primal_tol,
            iter_limit=self.iter_limit,
        )
        return np.asarray(x, dtype=float), int(flag), int(info["iterations"])

    def solve(self, problem: Problem) -> tuple[np.ndarray, bool, str, dict]:
        """``(x, ok, status, info)`` as :meth:`wbc.solvers.base.Solver._solve` returns them."""
        if self._rows is None or not self._rows.fits(problem):
            self._rows = StackedRows.allocate(problem)
        rows = self._rows
        if rows.A.shape[0] == 0:  # nothing constrains x: its least norm
            return np.zeros(problem.n), True, "solved", {"iterations": [0], "exit_flag": 1}
        rows.fill(problem)
        x, flag, iters = self._call(rows, rows.break_points)
        info = {"iterations": [iters], "exit_flag": flag}
        tol = HELD_ROW_TOLERANCE * self.primal_tol
        if flag > 0 and flag != 3:
            return x, True, "solved", info
        if flag == 3 and not hard_row_violations(problem.hard, x, tol):
            # as the cascade does with a level its backend fails on: the levels above are kept
            held = f"daqp: {exit_text(flag)}"
            return (
                x,
                True,
                f"solved; kept the levels above ({held})",
                {**info, "held_levels": [held]},
            )
        # the hard rows as the first soft level: their least violation, then the levels
        soft_hard = np.concatenate([[0], rows.break_points]).astype(np.int32)
        x_relaxed, flag_relaxed, _ = self._call(rows, soft_hard)
        bad = []
        if flag_relaxed > 0 and flag_relaxed != 3:
            violated = hard_row_violations(problem.hard, x_relaxed, tol)
            bad = [f"{label} by {v:.3g}" for label, v in violated[:6]]
        where = f"daqp: {exit_text(flag)}"
        if not bad:
            return x, False, where, {**info, "conflicting_rows": []}
        where += "; hard rows that cannot hold together: " + ", ".join(bad)
        if not self.relax:
            return x, False, where, {**info, "conflicting_rows": bad}
        info.update(exit_flag=flag_relaxed, relaxed_levels=[where])
        return x_relaxed, True, f"solved; relaxed {where}", info
