"""The summary of a study: per varied value or per bin of a sampled value, how runs fare.

For every group of runs (a value of a swept parameter or of a ``choice``, a bin of a sampled
number) and for all runs together: the number of runs, of safety stops and of runs that
raised; the fraction of runs that succeed by the criterion (:mod:`wbc.studies.criterion`)
with its Wilson score interval; and each metric's mean, standard deviation, minimum and
maximum over the runs that have it (a stopped run's metrics cover its shortened run). Written
as ``summary.md`` (the chosen metrics, mean +- standard deviation) and ``summary.csv`` (every
numeric metric).
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from wbc.studies.criterion import Criterion
from wbc.studies.dataset import META_FIRST, META_LAST
from wbc.studies.sampling import Distribution

Z_95 = 1.959963984540054
"""Standard normal quantile of a two-sided 95 % interval."""

DEFAULT_BINS = 5
"""Bins of a sampled number."""

DEFAULT_METRICS = (
    "force_rms",
    "force_peak",
    "contact_loss_s",
    "lateral_force_max",
    "limit_excess_max",
    "tracking_rms",
    "chattering",
)
"""Metrics of ``summary.md`` unless chosen (those the runs have)."""

_MARKDOWN_SPECIAL = "\\`<>|&"
"""Characters written with a backslash in markdown text: those that start HTML, entities, code
or a table cell (CommonMark and GitHub's tables read the backslash escapes); a ``(`` right
after a ``]`` is escaped too, so no ``[text](address)`` becomes a link."""


def markdown_text(value: Any) -> str:
    """``value`` as plain markdown text: one line, nothing read as markup.

    A backslash goes before every character that could start markup (HTML tags and
    entities, links, code, table cells), so a name or label written into a ``.md`` file
    shows as it is and never becomes HTML where the file is rendered; a bin such as
    ``[1, 2)`` stays as it is.
    """
    text = " ".join(str(value).split())
    out = []
    for i, c in enumerate(text):
        link = c == "(" and i > 0 and text[i - 1] == "]"
        out.append(f"\\{c}" if c in _MARKDOWN_SPECIAL or link else c)
    return "".join(out)


def markdown_code(value: Any) -> str:
    """``value`` as a markdown code span (fenced by more backticks than it holds)."""
    text = " ".join(str(value).split())
    longest, run = 0, 0
    for c in text:
        run = run + 1 if c == "`" else 0
        longest = max(longest, run)
    fence = "`" * (longest + 1)
    pad = " " if text.startswith("`") or text.endswith("`") else ""
    return f"{fence}{pad}{text}{pad}{fence}"


def wilson_interval(successes: int, n: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion.

    Args:
        successes: runs that succeed.
        n: runs.
        z: standard normal quantile (default: 95 %).

    Returns:
        ``(low, high)`` in [0, 1]; ``(nan, nan)`` for ``n == 0``.
    """
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    denom = 1.0 + z * z / n
    center = (p + z * z / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return max(0.0, center - half), min(1.0, center + half)


@dataclass(frozen=True)
class Grouping:
    """How the runs are grouped by one value column.

    Attributes:
        column: the dotted path.
        edges: bin edges of a sampled number (ascending; the last bin includes its upper
            edge); empty: one group per distinct value.
    """

    column: str
    edges: tuple[float, ...] = ()

    def group_of(self, value: Any) -> tuple[str, float | None, float | None, Any] | None:
        """``(label, low, high, sort key)`` of the group of ``value`` (None if missing)."""
        if value is None or (isinstance(value, float) and math.isnan(value)):
            return None
        if not self.edges:
            key = (0, value) if isinstance(value, int | float) else (1, str(value))
            return str(value), None, None, key
        e = self.edges
        i = int(np.clip(np.searchsorted(e, float(value), side="right") - 1, 0, len(e) - 2))
        close = "]" if i == len(e) - 2 else ")"
        return f"[{e[i]:.4g}, {e[i + 1]:.4g}{close}", e[i], e[i + 1], (0, i)


def grouping_for(
    column: str, dist: Distribution | None, values: Sequence[Any], bins: int = DEFAULT_BINS
) -> Grouping | None:
    """The grouping of a value column.

    Args:
        column: its dotted path.
        dist: its distribution; None for a swept value (grouped by value).
        values: the values of the runs (to bin a ``normal``).
        bins: bins of a sampled number.

    Returns:
        None for a ``seed`` (every run its own value: nothing to group).
    """
    if dist is None or dist.kind == "choice":
        return Grouping(column)
    if dist.kind == "seed":
        return None
    if dist.kind == "int":
        a, b = dist.params
        if b - a + 1 <= bins:
            return Grouping(column)
        return Grouping(column, tuple(np.linspace(a, b, bins + 1)))
    if dist.kind == "loguniform":
        low, high = dist.params
        return Grouping(column, tuple(np.geomspace(low, high, bins + 1)))
    if dist.kind == "uniform":
        low, high = dist.params
        return Grouping(column, tuple(np.linspace(low, high, bins + 1)))
    finite = [float(v) for v in values if isinstance(v, int | float) and math.isfinite(v)]
    if not finite or min(finite) == max(finite):
        return Grouping(column)
    return Grouping(column, tuple(np.linspace(min(finite), max(finite), bins + 1)))


def numeric_metrics(rows: Sequence[Mapping[str, Any]], value_columns: Sequence[str]) -> list[str]:
    """Columns of the rows that are numeric metrics (not booleans, not values or meta)."""
    skip = set(META_FIRST) | set(META_LAST) | set(value_columns)
    names: list[str] = []
    for row in rows:
        for k, v in row.items():
            if k in skip or k in names:
                continue
            if isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v):
                names.append(k)
    return names


def _stats(values: list[float]) -> dict[str, float | None]:
    if not values:
        return {"mean": None, "std": None, "min": None, "max": None}
    a = np.asarray(values, dtype=float)
    std = float(np.std(a, ddof=1)) if a.size > 1 else None
    return {"mean": float(a.mean()), "std": std, "min": float(a.min()), "max": float(a.max())}


def _group_row(parameter, label, lo, hi, rows, criterion, metrics) -> dict[str, Any]:
    n = len(rows)
    k = sum(criterion(r) for r in rows)
    ci_lo, ci_hi = wilson_interval(k, n)
    out: dict[str, Any] = {
        "parameter": parameter,
        "group": label,
        "low": lo,
        "high": hi,
        "runs": n,
        "stopped": sum(r.get("status") == "stopped" for r in rows),
        "errors": sum(r.get("status") in ("error", "lost") for r in rows),
        "successes": k,
        "success_rate": k / n if n else None,
        "ci_low": ci_lo,
        "ci_high": ci_hi,
    }
    for m in metrics:
        vals = [
            float(r[m])
            for r in rows
            if isinstance(r.get(m), int | float)
            and not isinstance(r.get(m), bool)
            and math.isfinite(r[m])
        ]
        for stat, v in _stats(vals).items():
            out[f"{m}_{stat}"] = v
    return out


def summarize(
    rows: Sequence[Mapping[str, Any]],
    groupings: Sequence[Grouping],
    criterion: Criterion,
    metrics: Sequence[str],
) -> list[dict[str, Any]]:
    """The summary rows: all runs first, then each grouping's groups in ascending order.

    Args:
        rows: the dataset's rows.
        groupings: the value columns to group by.
        criterion: what a successful run is.
        metrics: the metrics to give statistics of.
    """
    out = [_group_row("(all)", "all runs", None, None, list(rows), criterion, metrics)]
    for g in groupings:
        groups: dict[Any, tuple[str, Any, Any, list]] = {}
        for r in rows:
            found = g.group_of(r.get(g.column))
            if found is None:
                continue
            label, lo, hi, key = found
            groups.setdefault(key, (label, lo, hi, []))[3].append(r)
        for key in sorted(groups):
            label, lo, hi, members = groups[key]
            out.append(_group_row(g.column, label, lo, hi, members, criterion, metrics))
    return out


def _fmt(v: Any) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "-"
    return f"{v:.4g}" if isinstance(v, float) else str(v)


def metric_unit(metric: str) -> str:
    """The unit of a metric, as :data:`wbc.runs.metrics.METRIC_INFO` declares it ('' if none)."""
    from wbc.runs.metrics import metric_info

    info = metric_info(metric)
    return "" if info is None else info.unit


def _pct(v: float | None) -> str:
    return "-" if v is None or math.isnan(v) else f"{100 * v:.0f} %"


def summary_markdown(
    title: str, summary: Sequence[Mapping[str, Any]], criterion: Criterion, metrics: Sequence[str]
) -> str:
    """The markdown of a summary (see :func:`summarize`)."""
    total = summary[0]
    lines = [
        f"# {markdown_text(title)}",
        "",
        f"Success: the run completes and {markdown_code(criterion)} holds (a run that stops or "
        "raises never succeeds); intervals are 95 % Wilson score intervals; metrics are mean +- "
        "standard deviation over the runs that have them.",
        "",
        f"All runs: {total['successes']} of {total['runs']} succeed, "
        f"{_pct(total['success_rate'])} [{_pct(total['ci_low'])}, {_pct(total['ci_high'])}]; "
        f"{total['stopped']} stopped, {total['errors']} raised or lost.",
    ]
    head = ["group", "runs", "stopped", "errors", "success", "95 % interval"]
    head += [f"{m} [{metric_unit(m)}]" if metric_unit(m) else m for m in metrics]
    parameters = list(dict.fromkeys(s["parameter"] for s in summary[1:]))
    for p in parameters:
        table_head = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
        lines += ["", f"## {markdown_text(p)}", "", *table_head]
        for s in (s for s in summary if s["parameter"] == p):
            cells = [
                markdown_text(s["group"]),
                str(s["runs"]),
                str(s["stopped"]),
                str(s["errors"]),
                _pct(s["success_rate"]),
                f"{_pct(s['ci_low'])} - {_pct(s['ci_high'])}",
            ]
            for m in metrics:
                mean, std = s.get(f"{m}_mean"), s.get(f"{m}_std")
                cells.append(_fmt(mean) + ("" if std is None else f" +- {_fmt(std)}"))
            lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_summary(
    out: Path,
    title: str,
    summary: Sequence[Mapping[str, Any]],
    criterion: Criterion,
    md_metrics: Sequence[str],
    stem: str = "summary",
) -> tuple[Path, Path]:
    """Write ``<stem>.md`` (``md_metrics``) and ``<stem>.csv`` (every column of the summary)."""
    md_path, csv_path = out / f"{stem}.md", out / f"{stem}.csv"
    md_path.write_text(summary_markdown(title, summary, criterion, md_metrics))
    names: list[str] = []
    for s in summary:
        names += [k for k in s if k not in names]
    with csv_path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=names)
        writer.writeheader()
        writer.writerows(
            [{k: ("" if s.get(k) is None else s.get(k)) for k in names} for s in summary]
        )
    return md_path, csv_path
