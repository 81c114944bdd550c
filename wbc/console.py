"""What ``wbc run`` prints when a run is written: where it is, and its main metrics with units.

The metrics come in the order and with the units of :data:`wbc.metrics.METRIC_INFO`; what a
reader needs every time is shown (the outcome, tracking, force, the tick's cost), the limits
only where some were exceeded, and a metric without a value shows its reason if it has one.
Everything is in ``metrics.json`` and in the report.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

SHOWN_GROUPS = ("outcome", "tracking", "force", "limits")
"""The groups of :data:`wbc.metrics.GROUPS` shown whole (limits only where exceeded)."""

SHOWN_TIMING = ("tick_us_median", "tick_us_p99")
"""The timing metrics shown: the controller's cost per tick."""

_IN_HEADER = ("scenario", "solver", "warnings")


def format_value(value: Any, unit: str = "") -> str:
    """A metric's value for a reader: four significant digits, ``yes``/``no``, its unit."""
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        text = f"{value:.4g}" if math.isfinite(value) else str(value)
    else:
        text = str(value)
    return f"{text} {unit}" if unit else text


def _exceeded(name: str, value: Any) -> bool:
    """Whether a limits metric says that something went past a limit."""
    if not isinstance(value, int | float) or isinstance(value, bool):
        return False
    if name == "hard_violation_max":
        return value > 1e-6
    return value > 0 and (name.endswith("_ticks") or "_max" in name)


def summary_lines(metrics: dict[str, Any], out: str | Path) -> list[str]:
    """The lines ``wbc run`` prints for a written run.

    Args:
        metrics: the run's ``metrics.json``.
        out: its run directory.
    """
    from wbc.metrics import ordered_metrics

    out = Path(out)
    lines = [
        f"run directory: {out} ({metrics.get('scenario')}, solver {metrics.get('solver')})",
        f"report: {out / 'report.html'}",
    ]
    for name, value, info in ordered_metrics(metrics):
        if name in _IN_HEADER or name.endswith("_reason") or info is None:
            continue
        if info.group == "timing" and name not in SHOWN_TIMING:
            continue
        if info.group not in SHOWN_GROUPS and info.group != "timing":
            continue
        if info.group == "limits" and not _exceeded(name, value):
            continue
        if isinstance(value, list | dict):
            continue
        if value is None:
            reason = metrics.get(f"{name}_reason")
            if reason:
                lines.append(f"  {name}: none ({reason})")
            continue
        lines.append(f"  {name}: {format_value(value, info.unit)}")
    return lines
