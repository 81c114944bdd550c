"""The problem of one control tick, as every solver reads it: levels of rows, hard rows, weights.

A standalone module (numpy only): the stack fills a :class:`Problem` from the tasks' rows, the
solvers read it, and neither needs the other's imports. Building is apart from solving, so a test
can inspect a problem without a solver.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class LevelRows:
    """The rows of one level (or of the hard constraints) for one tick.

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
