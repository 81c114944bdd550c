"""``report.html``: one self-contained page per run directory and per study.

A run's page (:func:`write_run_report`, called by the run-directory writer) has the scenario's
name and description, the outcome (completed or the safety stop), the metrics as a table with
their units, the run's figures and its 3D replay. A study's page (:func:`write_study_report`,
called by ``wbc compare``, ``wbc sweep`` and ``wbc montecarlo``) has the description, one row
per run (its varied values, status and metrics with units, a link to the run's own report), the
study's summary and its figures.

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
from urllib.parse import quote

from wbc.studies.summary import DEFAULT_METRICS, metric_unit

__all__ = [
    "REPORT_FILE",
    "metric_unit",
    "run_report_html",
    "study_report_html",
    "write_run_report",
    "write_study_report",
]

REPORT_FILE = "report.html"

STUDY_METRICS = (*DEFAULT_METRICS, "tick_us_median")
"""Metrics of a study's table of runs (those the runs have): the summary's, and the tick cost."""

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


def _esc(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _shown(value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.4g}"
    if isinstance(value, list | tuple):
        return ", ".join(str(v) for v in value)
    return str(value)


def _numeric(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _png_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def _figures(paths: Sequence[Path]) -> str:
    if not paths:
        return "<p>No figures were written.</p>"
    items = [
        f'<figure><img alt="{_esc(p.stem)}" src="{_png_uri(p)}">'
        f"<figcaption>{_esc(p.name)}</figcaption></figure>"
        for p in paths
    ]
    return "\n".join(items)


def _page(title: str, body: str) -> str:
    return f"""<!DOCTYPE html>
<html lang="en">
<head><meta charset="utf-8"><title>{_esc(title)}</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>{_STYLE}</style></head>
<body>
{body}
</body>
</html>
"""


def _metrics_table(metrics: Mapping[str, Any]) -> str:
    """The run's metrics by meaning (:func:`wbc.metrics.ordered_metrics`), each with its unit.

    Groups in the order of :data:`wbc.metrics.GROUPS` (outcome, tracking, force, limits,
    solver, timing), each under a heading row; an undeclared metric comes last with unit ``-``.
    The scenario, solver, warnings and stop reason are shown above the table.
    """
    from wbc.metrics import ordered_metrics

    skip = {"scenario", "solver", "warnings", "stop_reason"}
    rows, group = [], None
    for name, value, info in ordered_metrics(dict(metrics)):
        if name in skip:
            continue
        this = info.group if info is not None else "other"
        if this != group:
            group = this
            rows.append(f'<tr class="group"><th colspan="4">{_esc(group)}</th></tr>')
        cls = ' class="num"' if _numeric(value) else ""
        unit = (info.unit if info is not None else "") or "-"
        meaning = info.meaning if info is not None else ""
        rows.append(
            f"<tr><td>{_esc(name)}</td><td{cls}>{_esc(_shown(value))}</td>"
            f"<td>{_esc(unit)}</td><td>{_esc(meaning)}</td></tr>"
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
    outcome = f'<span class="status-{status}">{_esc(status)}</span>'
    if stop:
        outcome += f": {_esc(stop)}"
    parts = [
        f"<h1>{_esc(name)}</h1>",
        f'<p class="description">{_esc(description)}</p>' if description else "",
        f"<p>Solver <b>{_esc(metrics.get('solver', '-'))}</b>; simulated "
        f"{_esc(_shown(metrics.get('duration_s')))} s; {outcome}.</p>",
    ]
    warnings = metrics.get("warnings") or []
    if warnings:
        items = "".join(f"<li>{_esc(w)}</li>" for w in warnings)
        parts.append(f"<h2>Warnings</h2><ul>{items}</ul>")
    parts += ["<h2>Metrics</h2>", _metrics_table(metrics), "<h2>Figures</h2>", _figures(figures)]
    parts.append("<h2>Replay</h2>")
    if replay is not None:
        parts.append(
            f'<iframe class="replay" src="{_esc(replay)}" title="3D replay"></iframe>'
            f'<p><a href="{_esc(replay)}">Open the replay alone</a> (drag to turn the view; '
            "the controls open the animation's play, pause and time).</p>"
        )
    else:
        parts.append("<p>No replay was written (the run was written without artifacts).</p>")
    files = ["scenario.yaml", "metrics.json", "timeseries.parquet"]
    links = ", ".join(f'<a href="{f}">{f}</a>' for f in files)
    parts.append(f"<h2>Files</h2><p>{links}</p>")
    return _page(f"wbc run: {name}", "\n".join(p for p in parts if p))


def write_run_report(run_dir: str | Path, record: Any) -> Path:
    """Write ``report.html`` into a run directory from what is already there.

    Args:
        run_dir: the run directory being written (figures and replay, if any, already in it).
        record: the :class:`wbc.runner.RunRecord` (its scenario and metrics).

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


def _status(value: Any) -> str:
    s = _esc(value or "-")
    return f'<span class="status-{s}">{s}</span>'


def study_report_html(
    out: str | Path,
    title: str,
    description: str,
    rows: Sequence[Mapping[str, Any]],
    values: Sequence[str] = (),
    figures: Sequence[Path] = (),
    summary: str = "",
) -> str:
    """The report page of a study.

    Args:
        out: the study's folder (links to the runs are relative to it).
        title: the page's heading.
        description: the base scenario's description.
        rows: one per run (the dataset's rows: ``run_id``, ``status``, ``stop_reason``, values,
            metrics, ``run_dir`` relative to ``out``).
        values: the varied or sampled dotted paths (columns shown after the run).
        figures: the study's PNG files.
        summary: the study's summary (markdown text, shown as it is).
    """
    out = Path(out)
    metrics = [m for m in STUDY_METRICS if any(_numeric(r.get(m)) for r in rows)]
    head = ["run", *values, "status"]
    head += [f"{m} [{metric_unit(m)}]" if metric_unit(m) else m for m in metrics]
    lines = ["<tr>" + "".join(f"<th>{_esc(h)}</th>" for h in head) + "<th>stop</th></tr>"]
    for r in rows:
        label = _esc(r.get("run_id"))
        run_dir = r.get("run_dir")
        if run_dir and (out / run_dir / REPORT_FILE).is_file():
            link = quote(Path(run_dir, REPORT_FILE).as_posix())
            label = f'<a href="{_esc(link)}">{label}</a>'
        cells = [f"<td>{label}</td>"]
        cells += [f"<td>{_esc(_shown(r.get(v)))}</td>" for v in values]
        cells.append(f"<td>{_status(r.get('status'))}</td>")
        cells += [f'<td class="num">{_esc(_shown(r.get(m)))}</td>' for m in metrics]
        cells.append(f"<td>{_esc(r.get('stop_reason') or '')}</td>")
        lines.append("<tr>" + "".join(cells) + "</tr>")
    counts = {s: sum(r.get("status") == s for r in rows) for s in ("completed", "stopped")}
    failed = len(rows) - counts["completed"] - counts["stopped"]
    parts = [
        f"<h1>{_esc(title)}</h1>",
        f'<p class="description">{_esc(description)}</p>' if description else "",
        f"<p>{len(rows)} runs: {counts['completed']} completed, {counts['stopped']} stopped, "
        f"{failed} raised or lost.</p>",
        "<h2>Runs</h2>",
        f'<table class="runs">{"".join(lines)}</table>',
    ]
    if summary:
        parts += ["<h2>Summary</h2>", f"<pre>{_esc(summary)}</pre>"]
    parts += ["<h2>Figures</h2>", _figures(figures)]
    return _page(title, "\n".join(p for p in parts if p))


def _description(scenario: str | None) -> str:
    if not scenario:
        return ""
    from wbc.errors import WbcError
    from wbc.scenario import load_scenario

    try:
        return load_scenario(scenario).spec.description
    except WbcError:
        return ""


def write_study_report(
    out: str | Path,
    title: str,
    scenario: str | None = None,
    values: Sequence[str] = (),
    summary_file: str = "summary.md",
) -> Path:
    """Write ``report.html`` of a study from its folder (``results.parquet``, PNGs, summary).

    Args:
        out: the study's folder.
        title: the page's heading.
        scenario: the base scenario (name or path) whose description is shown.
        values: the varied or sampled dotted paths.
        summary_file: the summary shown (if it exists).

    Returns:
        The page's path.
    """
    from wbc.studies.dataset import FILE_NAME, read_rows

    out = Path(out)
    rows = read_rows(out / FILE_NAME)
    summary_path = out / summary_file
    summary = summary_path.read_text(encoding="utf-8") if summary_path.is_file() else ""
    text = study_report_html(
        out,
        title,
        _description(scenario),
        rows,
        values,
        sorted(out.glob("*.png")),
        summary,
    )
    path = out / REPORT_FILE
    path.write_text(text, encoding="utf-8")
    return path
