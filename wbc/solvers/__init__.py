"""The three prioritisation schemes, registered by name in :data:`SOLVERS`."""

from wbc.solvers.base import SOLVERS, Solver, SolveResult
from wbc.solvers.hqp import HqpSolver
from wbc.solvers.nullspace import NullspaceSolver
from wbc.solvers.weighted import WeightedSolver, available_backends

__all__ = [
    "SOLVERS",
    "HqpSolver",
    "NullspaceSolver",
    "SolveResult",
    "Solver",
    "WeightedSolver",
    "available_backends",
]
