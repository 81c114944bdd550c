"""The optional parts of the install, and the one line that names a missing one.

The core install is what a controller needs; a command that needs more names the extra that adds
it, with the pip command (``pip install 'wbc[figures]'``), instead of failing on an import.
The extras are declared in ``pyproject.toml``; :data:`EXTRAS` lists the modules each provides.
"""

from __future__ import annotations

import importlib.util

from wbc.core.errors import WbcError

EXTRAS: dict[str, tuple[str, ...]] = {
    "figures": ("matplotlib",),
    "meshes": ("collada", "fast_simplification", "scipy", "platformdirs"),
    "studies": ("dask", "distributed", "pandas"),
    "notebooks": ("ipykernel", "ipywidgets"),
    "docs": ("mkdocs", "mkdocstrings"),
    "bench": ("pink",),
    "franka": ("pylibfranka",),
    "mujoco": ("mujoco",),
    "mcap": ("mcap",),
}
"""Extra -> the modules it installs (checked by :func:`require`)."""


def how_to_add(extra: str, module: str) -> str:
    """``the 'EXTRA' extra (MODULE is not installed): pip install 'wbc[EXTRA]'``."""
    return f"the '{extra}' extra ({module} is not installed): pip install 'wbc[{extra}]'"


class MissingExtra(WbcError):
    """A command needs an extra that is not installed; the message says how to add it."""

    def __init__(self, extra: str, what: str, module: str):
        self.extra = extra
        super().__init__(f"{what} needs {how_to_add(extra, module)}")


def missing(extra: str) -> str | None:
    """The first module of ``extra`` that is not installed, or None."""
    for module in EXTRAS[extra]:
        if importlib.util.find_spec(module) is None:
            return module
    return None


def require(extra: str, what: str) -> None:
    """Raise :class:`MissingExtra` if a module of ``extra`` is not installed.

    Args:
        extra: a key of :data:`EXTRAS`.
        what: what needs it, for the message (``"the run's figures"``).
    """
    module = missing(extra)
    if module is not None:
        raise MissingExtra(extra, what, module)
