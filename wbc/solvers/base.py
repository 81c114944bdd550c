"""What every solver returns, and the registry of solver names."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, ClassVar

import numpy as np

from wbc.core.registry import Registry
from wbc.core.spec import Spec
from wbc.solvers.problem import LevelRows, Problem

SOLVERS: Registry[type[Solver]] = Registry("solver")


class SolveStatus(str, Enum):
    """How a solve ended; every status but ``FAILED`` comes with a command."""

    SOLVED = "solved"
    """Every level solved as posed."""
    HELD = "held"
    """Solved, but a level whose QP failed although feasible was left at the levels above."""
    RELAXED = "relaxed"
    """Solved at the least violation of rows that could not all hold (``on_infeasible: relax``)."""
    FAILED = "failed"
    """No command: the message says why (infeasible hard rows, a backend failure, NaN rows)."""


@dataclass(slots=True)
class SolveDetails:
    """What a solver reports beside the command; a field a solver does not report is empty.

    Attributes:
        iterations: per level, the QP's iterations (-1: the level took the fast path).
        qp_levels: levels that ran their QP (``hqp``).
        ranks: per level, the rank of its rows in the null space above (``nullspace``).
        ignored_inequality_rows: inequality rows the pseudoinverse cannot express.
        held_levels: levels kept at the levels above, each with the backend's reason.
        relaxed_levels: levels solved at their least violation, each with its rows.
        conflicting_rows: the rows that cannot hold together, with by how much.
        non_finite_rows: level -> the rows holding a NaN or an infinity.
        exit_flag: the backend's exit flag (``daqp``).
        backend: the QP backend that solved (``weighted``).
    """

    iterations: tuple[int, ...] = ()
    qp_levels: int | None = None
    ranks: tuple[int, ...] = ()
    ignored_inequality_rows: int = 0
    held_levels: tuple[str, ...] = ()
    relaxed_levels: tuple[str, ...] = ()
    conflicting_rows: tuple[str, ...] = ()
    non_finite_rows: dict[str, list[int]] = field(default_factory=dict)
    exit_flag: int | None = None
    backend: str = ""

    @classmethod
    def of(cls, reported: dict[str, Any]) -> SolveDetails:
        """The details from what a solver's ``_solve`` reported (sequences become tuples).

        Raises:
            TypeError: a name that is not a field (a solver's typo is found at its first tick).
        """
        values: dict[str, Any] = {
            k: tuple(v) if isinstance(v, list) else v for k, v in reported.items()
        }
        return cls(**values)


@dataclass
class SolveResult:
    """Outcome of one solve.

    Attributes:
        x: the decision vector.
        status: how the solve ended (:class:`SolveStatus`).
        message: the backend's status or the failure's reason, as text.
        residual_eq: per level, ``||A x - b||`` of its equality rows.
        residual_in: per level, norm of the violation of its inequality rows.
        hard_violation: norm of the violation of the hard constraints.
        solve_us: solver time [us] (building the problem excluded).
        details: what the solver reports beside the command (iterations, ranks, ...).
    """

    x: np.ndarray
    status: SolveStatus
    message: str
    residual_eq: np.ndarray
    residual_in: np.ndarray
    hard_violation: float
    solve_us: float
    details: SolveDetails = field(default_factory=SolveDetails)

    @property
    def ok(self) -> bool:
        """Whether there is a command: every level solved, and the hard constraints hold."""
        return self.status is not SolveStatus.FAILED

    @property
    def relaxed(self) -> bool:
        """Whether rows that could not all hold were relaxed to their least violation."""
        return self.status is SolveStatus.RELAXED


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
        details = SolveDetails.of(info)
        if not ok:
            outcome = SolveStatus.FAILED
        elif details.relaxed_levels:
            outcome = SolveStatus.RELAXED
        elif details.held_levels:
            outcome = SolveStatus.HELD
        else:
            outcome = SolveStatus.SOLVED
        return SolveResult(
            x=x,
            status=outcome,
            message=status,
            residual_eq=res[:-1, 0],
            residual_in=res[:-1, 1],
            hard_violation=math.hypot(hard_eq, hard_in),
            solve_us=solve_us,
            details=details,
        )

    def _solve(self, problem: Problem) -> tuple[np.ndarray, bool, str, dict[str, Any]]:
        raise NotImplementedError
