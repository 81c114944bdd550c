"""The problem of one control tick, as every solver reads it: levels of rows, hard rows, weights.

A standalone module (numpy only): the stack fills a :class:`Problem` from the tasks' rows, the
solvers read it, and neither needs the other's imports. Building is apart from solving, so a test
can inspect a problem without a solver.
"""

from __future__ import annotations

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
        """``(||A x - b||, ||violation of lower <= C x <= upper||)`` at ``x``."""
        eq = float(np.linalg.norm(self.A @ x - self.b)) if self.m_eq else 0.0
        if self.m_in:
            cx = self.C @ x
            viol = np.maximum(0.0, np.maximum(cx - self.upper, self.lower - cx))
            return eq, float(np.linalg.norm(viol))
        return eq, 0.0


@dataclass
class Problem:
    """The problem of one tick: hard rows and the levels in priority order."""

    n: int
    hard: LevelRows
    levels: list[LevelRows]
