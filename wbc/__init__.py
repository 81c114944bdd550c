"""wbc: optimisation-based whole-body control of manipulators in contact."""

__version__ = "0.1.0"
