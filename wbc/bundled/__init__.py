"""The declarations shipped with wbc: robot descriptions, task stacks and scenarios.

In the repository they are the top-level folders ``robots/``, ``tasks/`` and ``scenarios/``;
``pyproject.toml`` maps them onto the packages ``wbc.bundled.robots``, ``wbc.bundled.tasks``
and ``wbc.bundled.scenarios``, so an editable install reads them where they are and a wheel
carries them inside ``wbc``. They are found through :mod:`importlib.resources`, whatever the
current working directory.
"""

from __future__ import annotations

import importlib.resources
from pathlib import Path

from wbc.core.errors import WbcError

KINDS = ("robots", "tasks", "scenarios")
"""The bundled folders."""


def bundled_dir(kind: str) -> Path:
    """The folder of the bundled declarations of one kind.

    Args:
        kind: ``robots``, ``tasks`` or ``scenarios``.

    Returns:
        An absolute path (robot YAMLs name their URDF relative to themselves, so the folder
        is used as a whole).

    Raises:
        ValueError: ``kind`` is not one of :data:`KINDS`.
        WbcError: the package is installed in a form that is not a folder (e.g. a zip file).
    """
    if kind not in KINDS:
        raise ValueError(f"unknown bundled kind {kind!r}; known: {', '.join(KINDS)}")
    folder = importlib.resources.files(f"wbc.bundled.{kind}")
    if not isinstance(folder, Path) or not folder.is_dir():
        raise WbcError(f"the bundled {kind} are not a folder ({folder}): install wbc unzipped")
    return folder.resolve()


def bundled_names(kind: str) -> list[str]:
    """Sorted names of the bundled declarations of one kind (the ``*.yaml`` file stems).

    Args:
        kind: ``robots``, ``tasks`` or ``scenarios``.
    """
    return sorted(p.stem for p in bundled_dir(kind).glob("*.yaml"))


__all__ = ["KINDS", "bundled_dir", "bundled_names"]
