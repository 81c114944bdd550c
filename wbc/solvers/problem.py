"""The problem of one control tick, as every solver reads it: levels of rows, hard rows, weights.

A standalone module (numpy, and the compiled core's view of a problem): the stack fills a
:class:`Problem` from the tasks' rows, the solvers read it, and neither needs the other's
imports. Building is apart from solving, so a test can inspect a problem without a solver.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from wbc._core import ProblemCore

ARRAYS = ("A", "b", "w_eq", "C", "lower", "upper", "w_in")
"""The arrays of :class:`LevelRows`, in the order the compiled solvers read them."""


@dataclass(frozen=True)
class LevelRows:
    """The rows of one level (or of the hard constraints) for one tick.

    Its arrays are float64 and C-contiguous (converted when built) and are written in place,
    never replaced (the class is frozen): the compiled solvers read them where they are
    (:meth:`Problem.core`).

    Attributes:
        name: level name.
        A, b: equality rows ``A x = b`` (m_eq, n), (m_eq,).
        w_eq: row weights (m_eq,).
        C, lower, upper: inequality rows ``lower <= C x <= upper``.
        w_in: row weights (m_in,).
        weight: level weight for the weighted solver.
        in_labels: one ``task.row`` label per inequality row (for messages).
    """

    name: str
    A: np.ndarray
    b: np.ndarray
    w_eq: np.ndarray
    C: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    w_in: np.ndarray
    weight: float
    in_labels: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        for name in ARRAYS:
            a = getattr(self, name)
            if not (isinstance(a, np.ndarray) and a.dtype == np.float64 and a.flags.c_contiguous):
                object.__setattr__(self, name, np.ascontiguousarray(a, dtype=np.float64))

    def group(self) -> tuple:
        """The rows as :class:`wbc._core.ProblemCore` reads a group of them.

        Returns:
            ``(A, b, w_eq, C, lower, upper, w_in, weight)``.
        """
        return (*(getattr(self, name) for name in ARRAYS), float(self.weight))

    @property
    def m_eq(self) -> int:
        """Number of equality rows."""
        return self.A.shape[0]

    @property
    def m_in(self) -> int:
        """Number of inequality rows."""
        return self.C.shape[0]

    def residual(self, x: np.ndarray) -> tuple[float, float]:
        """``(||A x - b||, ||violation of lower <= C x <= upper||)`` at ``x``.

        The norms are ``sqrt(r . r)``, what ``np.linalg.norm`` computes, without its overhead.
        """
        eq = 0.0
        if self.A.shape[0]:
            r = self.A @ x
            r -= self.b
            eq = math.sqrt(r @ r)
        if self.C.shape[0]:
            cx = self.C @ x
            viol = np.maximum(0.0, np.maximum(cx - self.upper, self.lower - cx))
            return eq, math.sqrt(viol @ viol)
        return eq, 0.0

    def checked_residual(self, x: np.ndarray) -> tuple[float, float]:
        """:meth:`residual` after a failed solve: NaN for a part that is undefined.

        An infinite coefficient of ``A`` or ``C`` or an infinite ``x`` makes ``inf * 0`` in the
        product (NaN, and numpy's "invalid value" warning): such a part is not evaluated, it is
        NaN. Finite coefficients and ``x`` give :meth:`residual`'s values (an infinite target or
        bound is no product: it stays what it gives).
        """
        if not np.isfinite(x).all():
            return math.nan, math.nan
        eq_finite = bool(np.isfinite(self.A).all())
        in_finite = bool(np.isfinite(self.C).all())
        if eq_finite and in_finite:
            return self.residual(x)
        eq = ineq = math.nan
        if eq_finite:
            eq = 0.0
            if self.A.shape[0]:
                r = self.A @ x - self.b
                eq = math.sqrt(r @ r)
        if in_finite:
            ineq = 0.0
            if self.C.shape[0]:
                cx = self.C @ x
                viol = np.maximum(0.0, np.maximum(cx - self.upper, self.lower - cx))
                ineq = math.sqrt(viol @ viol)
        return eq, ineq


@dataclass
class Problem:
    """The problem of one tick: hard rows and the levels in priority order."""

    n: int
    hard: LevelRows
    levels: list[LevelRows]
    _core: Any = field(default=None, init=False, repr=False, compare=False)

    def core(self) -> Any:
        """The problem as the compiled solvers read it (:class:`wbc._core.ProblemCore`).

        Built on first use from the arrays of the hard rows and of every level, which it reads
        in place from then on: the tasks' writes of each tick are what it sees. The levels are
        fixed once it is built (a level added to :attr:`levels` later is not seen).
        """
        if self._core is None:
            self._core = ProblemCore(self.n, self.hard.group(), [lv.group() for lv in self.levels])
        return self._core

    def __deepcopy__(self, memo: dict) -> Problem:
        """A copy with arrays of its own; its compiled view is built on its first use."""
        return Problem(self.n, copy.deepcopy(self.hard, memo), copy.deepcopy(self.levels, memo))
