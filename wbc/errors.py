"""One exception root for the project; every error carries the data that explains it."""

from __future__ import annotations

import difflib
from collections.abc import Iterable

MAX_FILE = 120
"""Longest file name shown in a message [characters]; longer ones lose their middle."""
MAX_PATH = 80
"""Longest place (dotted path) shown in a message [characters]; longer ones are cut."""
MAX_CAUSE = 200
"""Longest cause shown in a message [characters]; longer ones are cut."""
MAX_KNOWN = 120
"""Longest list of known names shown after an unknown one [characters]."""


def closest(name: str, known: Iterable[str]) -> str | None:
    """Return the known name closest to ``name`` (for "did you mean"), or None."""
    matches = difflib.get_close_matches(name, list(known), n=1, cutoff=0.5)
    return matches[0] if matches else None


def misspelling_of(missing: str, given: Iterable[object]) -> str:
    """`` (is 'tpye' a misspelling?)`` when a given key is close to the missing one, else ''."""
    hint = closest(missing, [str(k) for k in given])
    return f" (is {hint!r} a misspelling?)" if hint is not None else ""


def one_line(text: str, limit: int) -> str:
    """``text`` on one line (runs of white space made one space), cut to ``limit`` characters."""
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def name_list(names: Iterable[str], limit: int = MAX_KNOWN) -> str:
    """``a, b, c``, or as many as fit in ``limit`` characters and ``... (N in all)``."""
    names = list(names)
    shown: list[str] = []
    length = 0
    for name in names:
        length += len(name) + 2
        if length > limit:
            return f"{', '.join(shown)}, ... ({len(names)} in all)"
        shown.append(name)
    return ", ".join(shown) if shown else "none"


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
        self.path = one_line(path, MAX_PATH)
        self.cause = one_line(cause, MAX_CAUSE)
        path, cause = self.path, self.cause
        shown = self.file if len(self.file) <= MAX_FILE else f"{self.file[:40]}...{self.file[-77:]}"
        where = f"{shown}: {path}" if path else shown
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
        hint = closest(str(name), self.known)
        msg = f"unknown {kind} {one_line(repr(name), 60)}"
        if hint:
            msg += f" (did you mean {hint!r}?)"
        msg += f"; known: {name_list(self.known)}"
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


class OptionError(WbcError):
    """A bad command-line option value (``--vary``, ``--sample``...).

    Attributes:
        option: the option, e.g. ``--vary``.
        text: the value given.
        cause: what is wrong.
    """

    option = ""

    def __init__(self, text: str, cause: str):
        self.text, self.cause = text, cause
        super().__init__(f"{self.option} {text!r}: {cause}")
