"""What every solver returns, and the registry of solver names."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from wbc.core.registry import Registry
from wbc.core.spec import Spec
from wbc.solvers.problem import LevelRows, Problem

SOLVERS: Registry[type[Solver]] = Registry("solver")


@dataclass
class SolveResult:
    """Outcome of one solve.

    Attributes:
        x: the decision vector.
        ok: whether every level was solved (and hard constraints hold, for QP solvers).
        status: backend status or failure reason.
        residual_eq: per level, ``||A x - b||`` of its equality rows.
        residual_in: per level, norm of the violation of its inequality rows.
        hard_violation: norm of the violation of the hard constraints.
        solve_us: solver time [us] (building the problem excluded).
        info: solver-specific extras (iterations, ignored rows, ...).
        relaxed: the solver returned the least violation of rows that could not all hold
            (``hqp`` with ``on_infeasible: relax``).
    """

    x: np.ndarray
    ok: bool
    status: str
    residual_eq: np.ndarray
    residual_in: np.ndarray
    hard_violation: float
    solve_us: float
    info: dict[str, Any] = field(default_factory=dict)
    relaxed: bool = False


class SolverOptions(Spec):
    """Options every solver accepts."""

    regularization: float = 1e-8


class Solver:
    """Base class: ``solve(problem) -> SolveResult``; workspaces are allocated on first use."""

    name: ClassVar[str] = ""
    Options: ClassVar[type[SolverOptions]] = SolverOptions
    enforces_inequalities: ClassVar[bool] = True

    def __init__(self, options: SolverOptions | None = None):
        self.options = options or self.Options()

    def reset(self) -> None:
        """Forget warm starts."""

    def solve(self, problem: Problem) -> SolveResult:
        """Solve and attach residuals and timing."""
        t0 = time.perf_counter_ns()
        x, ok, status, info = self._solve(problem)
        solve_us = (time.perf_counter_ns() - t0) * 1e-3
        if not np.isfinite(x).all():
            ok, status = False, f"non-finite solution ({status})"
        if ok:  # one compiled call for every level (src/problem_rows.cpp)
            res = problem.core().residuals(x)  # (levels + 1, 2): the levels, then the hard rows
        else:  # a failed solve may hold rows with an infinity: their residual is undefined (NaN)
            groups = [*problem.levels, problem.hard]
            res = np.array([LevelRows.checked_residual(lv, x) for lv in groups]).reshape(-1, 2)
        hard_eq, hard_in = res[-1].tolist()
        return SolveResult(
            x=x,
            ok=ok,
            status=status,
            residual_eq=res[:-1, 0],
            residual_in=res[:-1, 1],
            hard_violation=math.hypot(hard_eq, hard_in),
            solve_us=solve_us,
            info=info,
            relaxed=bool(info.get("relaxed_levels")),
        )

    def _solve(self, problem: Problem) -> tuple[np.ndarray, bool, str, dict[str, Any]]:
        raise NotImplementedError
