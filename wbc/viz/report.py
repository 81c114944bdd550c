"""``report.html`` of a run directory, and the escaped HTML pieces every wbc page is made of.

A run's page (:func:`write_run_report`, a writer :func:`wbc.viz.artifacts.write_run` gives the
run directory) has the scenario's name and description, the outcome (completed or the safety
stop), the metrics as a table with their units, the run's figures and its 3D replay. A study's
page is :mod:`wbc.studies.report`'s, built from the same pieces.

Self-contained: the style sheet is inline and every figure is a PNG data URI, so the page needs
no server and no network. The replay is the run's own ``replay.html`` shown in an ``iframe``
by a relative link (a data URI would copy its megabytes into the page); links to the runs are
relative too, so a run or study folder can be moved or opened from disk as it is.
"""

from __future__ import annotations

import base64
import html
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

__all__ = [
    "REPORT_FILE",
    "escape",
    "figures_html",
    "is_number",
    "page_html",
    "run_report_html",
    "shown_value",
    "write_run_report",
]

REPORT_FILE = "report.html"

_STYLE = """
body {font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 1100px; color: #222;
      padding: 0 1em;}
h1 {font-size: 1.5em; margin-bottom: 0.2em;} h2 {font-size: 1.15em; margin-top: 1.6em;}
p.description {color: #444; margin-top: 0;}
table {border-collapse: collapse; font-size: 0.9em;}
th, td {border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left;}
td.num {text-align: right; font-variant-numeric: tabular-nums;}
th {background: #f2f2f2;}
tr.group th {background: #e4e9f0; text-transform: capitalize;}
.status-completed {color: #176317;} .status-stopped {color: #a35a00;}
.status-error, .status-lost {color: #b00020;}
figure {display: inline-block; margin: 0.5em 1em 0.5em 0; vertical-align: top;}
figure img {max-width: 520px; border: 1px solid #ddd;}
figcaption {font-size: 0.85em; color: #555;}
iframe.replay {width: 100%; height: 560px; border: 1px solid #ccc;}
pre {background: #f7f7f7; padding: 0.8em; overflow-x: auto; font-size: 0.85em;}
"""


def escape(value: Any) -> str:
    """``value`` as HTML text, quotes escaped too (every text a page shows goes through here)."""
    return html.escape(str(value), quote=True)


def shown_value(value: Any) -> str:
    """A value as a table shows it: ``-`` for none, numbers to four significant digits."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.4g}"
    if isinstance(value, list | tuple):
        return ", ".join(str(v) for v in value)
    return str(value)


def is_number(value: Any) -> bool:
    """Whether a table cell holds a number (right-aligned)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def _png_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def figures_html(paths: Sequence[Path]) -> str:
    """The PNG files as inline figures (data URIs), each captioned with its escaped name."""
    if not paths:
        return "<p>No figures were written.</p>"
    items = [
        f'<figure><img alt="{escape(p.stem)}" src="{_png_uri(p)}">'
        f"<figcaption>{escape(p.name)}</figcaption></figure>"
        for p in paths
    ]
    return "\n".join(items)


def page_html(title: str, body: str) -> str:
    """A whole self-contained page: the inline style sheet, the escaped title and ``body``."""
    return f"""<!DOCTYPE html>
<html lang="en">
<head><meta charset="utf-8"><title>{escape(title)}</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>{_STYLE}</style></head>
<body>
{body}
</body>
</html>
"""


def _metrics_table(metrics: Mapping[str, Any]) -> str:
    """The run's metrics by meaning (:func:`wbc.runs.metrics.ordered_metrics`), each with its unit.

    Groups in the order of :data:`wbc.runs.metric_registry.GROUPS` (outcome, tracking, force,
    limits, solver, timing, the packs'), each under a heading row; an undeclared metric comes
    last with unit ``-``.
    The scenario, solver, warnings and stop reason are shown above the table.
    """
    from wbc.runs.metrics import ordered_metrics

    skip = {"scenario", "solver", "warnings", "stop_reason"}
    rows, group = [], None
    for name, value, info in ordered_metrics(dict(metrics)):
        if name in skip:
            continue
        this = info.group if info is not None else "other"
        if this != group:
            group = this
            rows.append(f'<tr class="group"><th colspan="4">{escape(group)}</th></tr>')
        cls = ' class="num"' if is_number(value) else ""
        unit = (info.unit if info is not None else "") or "-"
        meaning = info.meaning if info is not None else ""
        rows.append(
            f"<tr><td>{escape(name)}</td><td{cls}>{escape(shown_value(value))}</td>"
            f"<td>{escape(unit)}</td><td>{escape(meaning)}</td></tr>"
        )
    head = "<tr><th>metric</th><th>value</th><th>unit</th><th>meaning</th></tr>"
    return f'<table class="metrics">{head}{"".join(rows)}</table>'


def run_report_html(
    name: str,
    description: str,
    metrics: Mapping[str, Any],
    figures: Sequence[Path] = (),
    replay: str | None = None,
) -> str:
    """The report page of one run.

    Args:
        name: the scenario's name.
        description: the scenario's description.
        metrics: the run's metrics (``metrics.json``).
        figures: the PNG files to show, in order.
        replay: the replay file, relative to the page (None: no replay was written).
    """
    completed = metrics.get("completed")
    stop = metrics.get("stop_reason")
    status = "completed" if completed else ("stopped" if stop else "not completed")
    outcome = f'<span class="status-{status}">{escape(status)}</span>'
    if stop:
        outcome += f": {escape(stop)}"
    parts = [
        f"<h1>{escape(name)}</h1>",
        f'<p class="description">{escape(description)}</p>' if description else "",
        f"<p>Solver <b>{escape(metrics.get('solver', '-'))}</b>; simulated "
        f"{escape(shown_value(metrics.get('duration_s')))} s; {outcome}.</p>",
    ]
    warnings = metrics.get("warnings") or []
    if warnings:
        items = "".join(f"<li>{escape(w)}</li>" for w in warnings)
        parts.append(f"<h2>Warnings</h2><ul>{items}</ul>")
    parts += ["<h2>Metrics</h2>", _metrics_table(metrics)]
    parts += ["<h2>Figures</h2>", figures_html(figures)]
    parts.append("<h2>Replay</h2>")
    if replay is not None:
        parts.append(
            f'<iframe class="replay" src="{escape(replay)}" title="3D replay"></iframe>'
            f'<p><a href="{escape(replay)}">Open the replay alone</a> (drag to turn the view; '
            "the controls open the animation's play, pause and time).</p>"
        )
    else:
        parts.append("<p>No replay was written (the run was written without artifacts).</p>")
    files = ["scenario.yaml", "metrics.json", "timeseries.parquet"]
    links = ", ".join(f'<a href="{f}">{f}</a>' for f in files)
    parts.append(f"<h2>Files</h2><p>{links}</p>")
    return page_html(f"wbc run: {name}", "\n".join(p for p in parts if p))


def write_run_report(run_dir: str | Path, record: Any) -> Path:
    """Write ``report.html`` into a run directory from what is already there.

    Args:
        run_dir: the run directory being written (figures and replay, if any, already in it).
        record: the :class:`wbc.runs.runner.RunRecord` (its scenario and metrics).

    Returns:
        The page's path.
    """
    run_dir = Path(run_dir)
    figures = sorted(run_dir.glob("*.png"))
    replay = "replay.html" if (run_dir / "replay.html").is_file() else None
    spec = record.scenario.spec
    text = run_report_html(spec.name, spec.description, record.metrics, figures, replay)
    path = run_dir / REPORT_FILE
    path.write_text(text, encoding="utf-8")
    return path
