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
MAX_LINE = 300
"""Longest line of a message about a flag (the flag, the place and the cause) [characters]."""
MAX_KNOWN = 120
"""Longest list of known names shown after an unknown one [characters]."""


MAX_ERRORS = 10
"""Most errors of one declaration shown in a message; the others are counted on a last line."""


def closest(name: str, known: Iterable[str]) -> str | None:
    """Return the known name closest to ``name`` (for "did you mean"), or None.

    Case does not count: ``HQP`` is closest to ``hqp``, and ``Rate_Hz`` to ``rate_hz``.
    """
    known = [str(k) for k in known]
    folded: dict[str, str] = {}
    for k in known:
        folded.setdefault(k.casefold(), k)
    matches = difflib.get_close_matches(str(name).casefold(), list(folded), n=1, cutoff=0.5)
    return folded[matches[0]] if matches else None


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


def _shown_file(file: str) -> str:
    return file if len(file) <= MAX_FILE else f"{file[:40]}...{file[-77:]}"


def _line(shown: str, path: str, cause: str) -> str:
    return f"{shown}: {path}: {cause}" if path else f"{shown}: {cause}"


class ScenarioError(WbcError):
    """A declaration (scenario, stack, robot YAML) is invalid.

    The message is one line ``FILE: PATH: CAUSE`` per error: the first error, then the others
    (``more``), at most :data:`MAX_ERRORS` lines and one that counts the rest.

    Attributes:
        file: the YAML file (or "<override>" for a command-line value, see
            :class:`OverrideError`).
        path: the dotted path inside it, e.g. ``controller.stack.levels[1].tasks[0].kp``.
        cause: what was wrong and what was expected.
        more: ``(path, cause)`` of the other errors found in the same declaration.
    """

    def __init__(self, file: str, path: str, cause: str, more: Iterable[tuple[str, str]] = ()):
        self.file = str(file)
        self.path = one_line(path, MAX_PATH)
        self.cause = one_line(cause, MAX_CAUSE)
        self.more = [(one_line(p, MAX_PATH), one_line(c, MAX_CAUSE)) for p, c in more]
        super().__init__(self._text(_shown_file(self.file)))

    def _text(self, shown: str) -> str:
        """The message, each error on a line starting with ``shown`` (the file or the flag)."""
        lines = [_line(shown, self.path, self.cause)]
        lines += [_line(shown, p, c) for p, c in self.more[: MAX_ERRORS - 1]]
        hidden = len(self.more) - (MAX_ERRORS - 1)
        if hidden > 0:
            lines.append(f"{shown}: and {hidden} more error(s)")
        return "\n".join(lines)

    @property
    def errors(self) -> list[tuple[str, str]]:
        """``(path, cause)`` of every error, the first one first."""
        return [(self.path, self.cause), *self.more]

    def relocated(self, file: str, prefix: str = "") -> ScenarioError:
        """The same errors, placed in ``file`` and under the dotted path ``prefix``."""

        def place(path: str) -> str:
            if not prefix:
                return path
            return f"{prefix}{path}" if path.startswith("[") or not path else f"{prefix}.{path}"

        return ScenarioError(
            file, place(self.path) or prefix, self.cause, [(place(p), c) for p, c in self.more]
        )


def placed(file: str, path: str, exc: BaseException) -> ScenarioError:
    """``exc`` as an error of the declaration ``file`` at ``path``; raise it ``from exc``.

    The one way an error found while building a piece is named at its place in the file that
    declared it: ``raise placed(file, "controller.solver", exc) from exc``. A
    :class:`ScenarioError` keeps its cause and its other errors (and its own file when ``file``
    is empty); any other error's message becomes the cause. Chained, the original stays
    reachable (``wbc --debug`` prints the chain).
    """
    if isinstance(exc, ScenarioError):
        return ScenarioError(file or exc.file, path, exc.cause, exc.more)
    return ScenarioError(file, path, str(exc))


class OverrideError(ScenarioError):
    """A command-line value that cannot be applied or is invalid.

    The message names the flag (``--set controller.rate_hz=-5: ...``, ``--solver qp: ...``)
    instead of a file; ``file`` stays ``"<override>"`` when the value cannot be applied at all
    (a path that does not parse, a place that does not exist), else it is the flag.

    Attributes:
        flag: the flag as given, e.g. ``--set controller.rate_hz=-5``.
    """

    def __init__(
        self,
        flag: str,
        path: str,
        cause: str,
        more: Iterable[tuple[str, str]] = (),
        structural: bool = False,
    ):
        self.flag = one_line(flag, MAX_FILE)
        room = max(MAX_CAUSE // 2, MAX_LINE - len(self.flag) - len(one_line(path, MAX_PATH)) - 4)
        cut = [(p, one_line(c, room)) for p, c in more]
        super().__init__(self.flag, path, one_line(cause, min(room, MAX_CAUSE)), cut)
        self.file = "<override>" if structural else self.flag
        self.args = (self._text(self.flag),)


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
