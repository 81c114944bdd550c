"""One exception root for the project; every error carries the data that explains it."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def closest(name: str, known: Iterable[str]) -> str | None:
    """Return the known name closest to ``name`` (for "did you mean"), or None."""
    matches = difflib.get_close_matches(name, list(known), n=1, cutoff=0.5)
    return matches[0] if matches else None


class WbcError(Exception):
    """Root of every error raised on purpose by wbc."""


class ScenarioError(WbcError):
    """A declaration (scenario, stack, robot YAML) is invalid.

    Attributes:
        file: the YAML file (or "<override>" for a command-line value).
        path: the dotted path inside it, e.g. ``controller.stack.levels[1].tasks[0].kp``.
        cause: what was wrong and what was expected.
    """

    def __init__(self, file: str, path: str, cause: str):
        self.file = str(file)
        self.path = path
        self.cause = cause
        where = f"{self.file}: {path}" if path else self.file
        super().__init__(f"{where}: {cause}")


class UnknownName(WbcError):
    """A name (task, solver, robot, frame, backend...) is not registered.

    Attributes:
        kind: what sort of name it is ("task", "solver", ...).
        name: the name given.
        known: the valid names.
    """

    def __init__(self, kind: str, name: str, known: Iterable[str]):
        self.kind = kind
        self.name = name
        self.known = sorted(known)
        hint = closest(name, self.known)
        msg = f"unknown {kind} {name!r}"
        if hint:
            msg += f" (did you mean {hint!r}?)"
        msg += f"; known: {', '.join(self.known) if self.known else 'none'}"
        super().__init__(msg)


class FrameNotFound(UnknownName):
    """A frame name is not in the robot model."""

    def __init__(self, name: str, known: Iterable[str]):
        super().__init__("frame", name, known)


class SolverFailure(WbcError):
    """A solver could not produce a usable solution.

    Attributes:
        solver: solver name.
        level: index of the level (0-based) that failed, or None.
        status: backend status text.
    """

    def __init__(self, solver: str, status: str, level: int | None = None):
        self.solver = solver
        self.level = level
        self.status = status
        where = f" at level {level}" if level is not None else ""
        super().__init__(f"solver {solver!r} failed{where}: {status}")
