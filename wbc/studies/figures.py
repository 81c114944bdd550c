"""Figures of a study: each metric against each varied or sampled value, one PNG per value.

``DIR/metrics_vs_<path>.png`` has one panel per numeric metric; each run is a point: a run
that succeeds (by the study's criterion) a filled circle, one that completes without
succeeding an open circle, a safety stop a cross. Runs that raised have no metrics and are
counted in the title.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from wbc.studies.summary import metric_unit

MAX_PANELS = 30
"""Most metric panels in one figure (the first ones in the dataset's order)."""


def _plain(text: str) -> str:
    """``text`` shown as it is by matplotlib (a ``$`` would start mathematical text)."""
    return str(text).replace("$", r"\$")


def figure_name(path: str) -> str:
    """The file name of the figure of a value column, e.g. ``metrics_vs_plant.dt.png``."""
    return "metrics_vs_" + re.sub(r"[^A-Za-z0-9_.=+-]+", "_", path).strip("_") + ".png"


def _number(v: Any) -> float | None:
    if isinstance(v, bool):
        return float(v)
    if isinstance(v, int | float) and math.isfinite(v):
        return float(v)
    return None


def metric_figures(
    rows: Sequence[Mapping[str, Any]],
    columns: Sequence[str],
    metrics: Sequence[str],
    succeeds: Callable[[Mapping[str, Any]], bool],
    out: Path,
    log_x: Sequence[str] = (),
) -> list[Path]:
    """Write one figure per value column (see the module docstring).

    Args:
        rows: the dataset's rows.
        columns: the value columns (x axes); a column of names is drawn as categories.
        metrics: the metrics (one panel each).
        succeeds: the success criterion.
        out: destination folder.
        log_x: columns drawn on a logarithmic x axis (a ``loguniform`` sample).

    Returns:
        The files written (none without metrics).
    """
    metrics = list(metrics)[:MAX_PANELS]
    if not metrics or not rows:
        return []
    from matplotlib.figure import Figure

    files = []
    raised = sum(r.get("status") in ("error", "lost") for r in rows)
    for col in columns:
        xs_raw = [r.get(col) for r in rows]
        numeric = all(_number(x) is not None for x in xs_raw if x is not None)
        cats = sorted({str(x) for x in xs_raw if x is not None}) if not numeric else []
        ncol = min(4, len(metrics))
        nrow = math.ceil(len(metrics) / ncol)
        fig = Figure(figsize=(3.4 * ncol, 2.6 * nrow + 0.6), layout="constrained")
        axes = np.atleast_1d(fig.subplots(nrow, ncol, squeeze=False)).ravel()
        for ax, m in zip(axes, metrics, strict=False):
            for kind, marker, face in (
                ("ok", "o", "tab:green"),
                ("fail", "o", "none"),
                ("stop", "x", "tab:red"),
            ):
                xs, ys = [], []
                for r, x in zip(rows, xs_raw, strict=True):
                    y = _number(r.get(m))
                    if x is None or y is None:
                        continue
                    status = r.get("status")
                    this = "stop" if status == "stopped" else "ok" if succeeds(r) else "fail"
                    if this != kind:
                        continue
                    xs.append(_number(x) if numeric else cats.index(str(x)))
                    ys.append(y)
                if xs:
                    color = "tab:red" if kind == "stop" else "tab:green"
                    if kind == "fail":
                        color = "tab:orange"
                    ax.scatter(
                        xs,
                        ys,
                        s=16,
                        marker=marker,
                        facecolors=face if kind != "stop" else color,
                        edgecolors=color,
                        linewidths=1.0,
                    )
            if not numeric:
                labels = [_plain(c) for c in cats]
                ax.set_xticks(range(len(cats)), labels, rotation=30, fontsize="small")
            elif col in log_x:
                ax.set_xscale("log")
            unit = metric_unit(m)
            ax.set_title(f"{m} [{unit}]" if unit else m, fontsize="small")
            ax.grid(True, alpha=0.3)
        for ax in axes[len(metrics) :]:
            ax.set_visible(False)
        note = f"; {raised} run(s) raised, not shown" if raised else ""
        fig.suptitle(
            f"metrics against {_plain(col)} ({len(rows)} runs; filled: success, open: no success, "
            f"x: safety stop{note})",
            fontsize="medium",
        )
        path = out / figure_name(col)
        fig.savefig(path, dpi=90)
        files.append(path)
    return files
