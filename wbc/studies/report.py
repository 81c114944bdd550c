"""``report.html`` of a study: one self-contained page per ``compare``, ``sweep`` or ``montecarlo``.

It has the base scenario's description, one row per run (its varied values, status and metrics
with units, a link to the run's own report), the study's summary and its figures, built from
the escaped pieces of :mod:`wbc.viz.report`; links are relative, so the folder can be moved.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import quote

from wbc.studies.summary import DEFAULT_METRICS, metric_unit
from wbc.viz.report import REPORT_FILE, escape, figures_html, is_number, page_html, shown_value

__all__ = ["STUDY_METRICS", "study_report_html", "write_study_report"]

STUDY_METRICS = (*DEFAULT_METRICS, "tick_us_median")
"""Metrics of a study's table of runs (those the runs have): the summary's, and the tick cost."""


def _status(value: Any) -> str:
    s = escape(value or "-")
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
    metrics = [m for m in STUDY_METRICS if any(is_number(r.get(m)) for r in rows)]
    head = ["run", *values, "status"]
    head += [f"{m} [{metric_unit(m)}]" if metric_unit(m) else m for m in metrics]
    lines = ["<tr>" + "".join(f"<th>{escape(h)}</th>" for h in head) + "<th>stop</th></tr>"]
    for r in rows:
        label = escape(r.get("run_id"))
        run_dir = r.get("run_dir")
        if run_dir and (out / run_dir / REPORT_FILE).is_file():
            link = quote(Path(run_dir, REPORT_FILE).as_posix())
            label = f'<a href="{escape(link)}">{label}</a>'
        cells = [f"<td>{label}</td>"]
        cells += [f"<td>{escape(shown_value(r.get(v)))}</td>" for v in values]
        cells.append(f"<td>{_status(r.get('status'))}</td>")
        cells += [f'<td class="num">{escape(shown_value(r.get(m)))}</td>' for m in metrics]
        cells.append(f"<td>{escape(r.get('stop_reason') or '')}</td>")
        lines.append("<tr>" + "".join(cells) + "</tr>")
    counts = {s: sum(r.get("status") == s for r in rows) for s in ("completed", "stopped")}
    failed = len(rows) - counts["completed"] - counts["stopped"]
    parts = [
        f"<h1>{escape(title)}</h1>",
        f'<p class="description">{escape(description)}</p>' if description else "",
        f"<p>{len(rows)} runs: {counts['completed']} completed, {counts['stopped']} stopped, "
        f"{failed} raised or lost.</p>",
        "<h2>Runs</h2>",
        f'<table class="runs">{"".join(lines)}</table>',
    ]
    if summary:
        parts += ["<h2>Summary</h2>", f"<pre>{escape(summary)}</pre>"]
    parts += ["<h2>Figures</h2>", figures_html(figures)]
    return page_html(title, "\n".join(p for p in parts if p))


def _description(scenario: str | None) -> str:
    if not scenario:
        return ""
    from wbc.core.errors import WbcError
    from wbc.runs.scenario import load_scenario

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
