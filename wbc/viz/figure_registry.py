"""The figures of a run, registered by name: the package's own and every pack's.

A run figure is a function ``figure(columns, spec) -> matplotlib Figure | None`` of the run's
time-series columns and its validated scenario spec; it returns None when the columns it draws
are not there. :func:`wbc.viz.figures.write_figures` writes ``<name>.png`` for each one that
draws. This module imports no matplotlib, so a pack registers its figures lazily at no cost::

    FIGURES.register_lazy("gierlak_delta", "wbc.papers.gierlak2021.figures")
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any

from wbc.core.registry import Registry

RunFigure = Callable[[Mapping[str, Any], Any], Any]
"""``figure(columns, spec) -> Figure | None``."""

FIGURES: Registry[RunFigure] = Registry("figure", packs=True)
"""Figure name (the PNG's stem) -> the function that draws it."""

for _name in ("force", "path", "tracking_error", "switching_gains"):  # wbc.viz.figures' own
    FIGURES.register_lazy(_name, "wbc.viz.figures")
