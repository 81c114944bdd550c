"""What ``wbc run`` prints when a run is written: where it is, and its main metrics with units.

The metrics come in the order and with the units of :data:`wbc.runs.metrics.METRIC_INFO`; what a
reader needs every time is shown (the outcome, tracking, force, the tick's cost), the limits
only where some were exceeded, and a metric without a value shows its reason if it has one.
Everything is in ``metrics.json`` and in the report.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Any

SHOWN_GROUPS = ("outcome", "tracking", "force", "limits")
"""The groups of :data:`wbc.runs.metric_registry.GROUPS` shown whole (limits: where exceeded)."""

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
    from wbc.runs.metrics import ordered_metrics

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


def write_and_report(record, out: Path, also=(), extra_lines=()) -> int:
    """Write a run directory, print its summary, warnings and stop; the command's exit code.

    What ``wbc run`` and ``wbc hw run`` do once their loop has ended. ``also``: more writers of
    the run's files (:func:`wbc.viz.artifacts.write_run`); ``extra_lines``: printed after the
    summary.
    """
    from wbc.core.exit_codes import EXIT_INTERRUPTED, EXIT_OK, EXIT_SAFETY_STOP
    from wbc.core.stop import StopKind
    from wbc.viz.artifacts import write_run

    try:
        write_run(record, out, also=also)
    except KeyboardInterrupt:
        print(f"interrupted: the run directory is written: {out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    m = record.metrics
    print("\n".join([*summary_lines(m, out), *extra_lines]))
    for w in m.get("warnings") or ():
        print(f"warning: {w}", file=sys.stderr)
    if record.stop is not None and record.stop.kind is StopKind.INTERRUPTED:
        print(f"interrupted: what ran is in {out}", file=sys.stderr)
        return EXIT_INTERRUPTED
    if record.stop_reason:
        print(f"stopped: {record.stop_reason}", file=sys.stderr)
        return EXIT_SAFETY_STOP
    return EXIT_OK
