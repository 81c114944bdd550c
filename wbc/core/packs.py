"""Packs: folders of tasks, updaters, figures, metrics and studies that register themselves.

A pack is a Python package whose ``__init__`` registers its entries in wbc's registries
(:func:`wbc.core.registry.Registry.register_lazy` keeps that cheap: the module of an entry is
imported when the entry is first asked for). The two papers wbc reproduces are packs
(``wbc/papers/solanes2018``, ``wbc/papers/gierlak2021``), and so is a user's folder. Packs are
found, once, the first time any registry is consulted:

- every sub-package of :mod:`wbc.papers` (adding a paper is adding one folder);
- every package an installed distribution declares in the ``wbc.packs`` entry-point group;
- every folder named in the ``WBC_PACKS`` environment variable (separated by ``os.pathsep``),
  or passed to :func:`load_pack` (``wbc --pack DIR``).

No generic wing imports a pack: the registries find them here by name.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import importlib.util
import os
import pkgutil
import sys
from pathlib import Path

from wbc.core.errors import WbcError

ENTRY_POINT_GROUP = "wbc.packs"
"""The entry-point group of installed packs."""
ENV_VAR = "WBC_PACKS"
"""The environment variable listing pack folders."""
PAPERS = "wbc.papers"
"""The package whose sub-packages are the bundled packs."""

_loaded: dict[str, str] = {}  # pack name -> where it came from
_state = {"started": False}


def load_packs() -> dict[str, str]:
    """Import every pack once (see the module docstring); return name -> origin."""
    if _state["started"]:
        return dict(_loaded)
    _state["started"] = True  # before importing: a pack's registrations consult the registries
    papers = importlib.import_module(PAPERS)
    for info in sorted(pkgutil.iter_modules(papers.__path__), key=lambda i: i.name):
        if info.ispkg:
            _import(f"{PAPERS}.{info.name}", info.name, f"{PAPERS}.{info.name}")
    for entry in sorted(importlib.metadata.entry_points(group=ENTRY_POINT_GROUP), key=str):
        _import(entry.value, entry.name, f"entry point {entry.name} = {entry.value}")
    for folder in filter(None, os.environ.get(ENV_VAR, "").split(os.pathsep)):
        load_pack(folder, origin=f"{ENV_VAR}={folder}")
    return dict(_loaded)


def load_pack(folder: str | Path, origin: str | None = None) -> str:
    """Import the pack in ``folder`` (a package: a folder with an ``__init__.py``).

    Its modules import each other as ``wbc_pack_<folder name>.<module>`` or relatively.

    Returns:
        The pack's name (the folder's name).

    Raises:
        WbcError: the folder is not a package, or importing it failed (the cause chained).
    """
    path = Path(folder).expanduser().resolve()
    init = path / "__init__.py"
    if not init.is_file():
        raise WbcError(f"pack {folder}: not a folder with an __init__.py")
    name = path.name
    if name in _loaded:
        return name
    module_name = f"wbc_pack_{name}"
    spec = importlib.util.spec_from_file_location(
        module_name, init, submodule_search_locations=[str(path)]
    )
    if spec is None or spec.loader is None:
        raise WbcError(f"pack {folder}: cannot be imported from {init}")
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    _loaded[name] = origin or str(path)
    try:
        spec.loader.exec_module(module)
    except Exception as exc:
        del sys.modules[module_name], _loaded[name]
        raise WbcError(f"pack {folder}: importing it failed: {type(exc).__name__}: {exc}") from exc
    return name


def _import(module: str, name: str, origin: str) -> None:
    if name in _loaded:
        return
    _loaded[name] = origin
    try:
        importlib.import_module(module)
    except Exception as exc:
        del _loaded[name]
        raise WbcError(f"pack {name} ({origin}): importing it failed: {exc}") from exc
