"""``wbc compare``: one scenario through several solvers or stacks, metrics side by side.

Each variant is a complete run directory under ``OUT/<label>/``; the table of metrics is written
as ``OUT/compare.md`` (markdown) and ``OUT/compare.csv``, one row per variant in
``OUT/results.parquet`` (:mod:`wbc.studies.dataset`), the time series of the variants are
overlaid in one figure per quantity, and ``OUT/report.html`` shows it all (:mod:`wbc.viz.report`).
Variants are tasks on a Dask cluster (:mod:`wbc.studies`: a local one of ``--jobs`` worker
processes, or ``--scheduler ADDRESS``), each deterministic, so the table does not depend on the
number of workers; a variant already in ``OUT/results.parquet`` is not run again (``--fresh``
runs it anyway).
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from wbc.core.errors import WbcError
from wbc.core.exit_codes import EXIT_OK, EXIT_RUNS_FAILED
from wbc.runs.rundir import slug
from wbc.studies.cluster import stderr_log
from wbc.studies.summary import markdown_text

TABLE_METRICS: tuple[tuple[str, str], ...] = (
    ("completed", ""),
    ("force_rms", "N"),
    ("force_peak", "N"),
    ("contact_loss_s", "s"),
    ("lateral_force_max", "N"),
    ("time_over_limit_s", "s"),
    ("limit_excess_max", "N"),
    ("tracking_rms", "mm"),
    ("chattering", "cmd/s"),
    ("level1_residual_max", ""),
    ("tick_us_median", "us"),
    ("tick_us_p99", "us"),
)
"""Metrics of the comparison table and the unit they are shown in."""


@dataclass(frozen=True)
class Variant:
    """One run of a comparison.

    Attributes:
        label: its name in the table and its run directory.
        scenario: scenario name or path.
        overrides: ``dotted.path=value`` assignments.
        solver: overrides the scenario's solver (None keeps it).
    """

    label: str
    scenario: str
    overrides: tuple[str, ...] = ()
    solver: str | None = None


@dataclass
class VariantResult:
    """Outcome of one variant: its metrics, run directory and stop reason.

    ``status`` is ``completed``, ``stopped`` (a safety stop), ``error`` (the run raised: the
    exception is the stop reason, the metrics are empty) or ``lost`` (its worker died every
    time it was tried).
    """

    variant: Variant
    metrics: dict[str, Any]
    out_dir: Path | None
    stop_reason: str | None = None
    columns: dict[str, Any] = field(default_factory=dict, repr=False)
    status: str = "completed"


def run_variants(
    variants: Sequence[Variant],
    out: Path | None,
    jobs: int | None = None,
    progress: bool = True,
    artifacts: bool = True,
    *,
    scheduler: str | None = None,
    resume: bool = True,
    values: Sequence[Mapping[str, Any]] | None = None,
    log: Callable[[str], None] | None = None,
    study: str = "compare",
) -> list[VariantResult]:
    """Run every variant into ``out/<label>`` on a Dask cluster, results in the given order.

    The runs are tasks of :func:`wbc.studies.execute.run_study`: a local cluster of ``jobs``
    worker processes, or the cluster at ``scheduler``; ``out/results.parquet`` gets one row
    per variant, and a variant already there (same resolved scenario) is not run again.

    Args:
        variants: the runs (labels must be distinct).
        out: parent directory of the run directories; None keeps the results in memory only.
        jobs: worker processes of the local cluster (default: one per core).
        progress: print one line per finished variant to stderr.
        artifacts: write figures and replays into every run directory.
        scheduler: address of an existing Dask scheduler instead of a local cluster.
        resume: reuse the variants already in ``out/results.parquet``.
        values: per variant, the varied values (columns of the dataset, by dotted path).
        log: receives the lines about the cluster and the resume (None: silent).
        study: the kind of study ``out`` is marked with (:func:`wbc.runs.rundir.claim_study_dir`).

    Raises:
        WbcError: a bad scenario, override or solver (every variant is built before any run
            starts), bad cluster options, or an ``out`` that is a folder of the user's.
    """
    from wbc.runs.scenario import load_scenario
    from wbc.runs.session import Session
    from wbc.studies.cluster import check_cluster_options
    from wbc.studies.execute import run_study
    from wbc.studies.task import make_task

    labels = [v.label for v in variants]
    if len(set(labels)) != len(labels):
        raise WbcError(f"variant labels must be distinct, got {labels}")
    check_cluster_options(scheduler, jobs)
    values = list(values) if values is not None else [{} for _ in variants]
    tasks = []
    for v, vals in zip(variants, values, strict=True):
        # the solver is part of the resolved scenario the worker receives
        overrides = list(v.overrides) + ([f"controller.solver={v.solver}"] if v.solver else [])
        scenario = load_scenario(v.scenario, overrides)
        Session(scenario)  # fail early, before hours of runs, on a typo in the last variant
        run_dir = None if out is None else Path(out) / slug(v.label)
        tasks.append(make_task(v.label, scenario, dict(vals), run_dir, artifacts, True))
    folders = [None if out is None else Path(out) / slug(v.label) for v in variants]
    if out is not None and len(set(folders)) < len(folders):
        raise WbcError("two variants would share one run directory: give them distinct labels")
    if out is not None:
        from wbc.runs.rundir import claim_study_dir

        claim_study_dir(out, study)
    ran = run_study(
        tasks, out, scheduler=scheduler, jobs=jobs, resume=resume, progress=progress, log=log
    )
    return [
        VariantResult(
            v,
            o.metrics,
            folder,
            o.stop_reason,
            o.columns if o.columns is not None else {},
            o.status,
        )
        for v, o, folder in zip(variants, ran.outcomes, folders, strict=True)
    ]


def _shown(key: str, value: Any) -> str:
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if key == "tracking_rms":
            value *= 1e3
        return f"{value:.4g}"
    return str(value)


def metrics_table(
    results: Sequence[VariantResult], extra: Sequence[Mapping[str, Any]] | None = None
) -> tuple[str, list[dict[str, Any]]]:
    """The markdown table and the CSV rows of the results.

    Args:
        results: the runs, one row each.
        extra: per run, columns shown between its label and the metrics (a sweep's values).

    Returns:
        The markdown (``tracking_rms`` in mm) and the CSV rows (SI values as in
        ``metrics.json``).
    """
    extra = list(extra) if extra is not None else [{} for _ in results]
    keys = list(extra[0]) if extra else []
    head = ["variant", *map(markdown_text, keys)]
    head += [f"{k} [{u}]" if u else k for k, u in TABLE_METRICS]
    lines = ["| " + " | ".join(head) + " |", "|---" * len(head) + "|"]
    rows = []
    for r, vals in zip(results, extra, strict=True):
        m = r.metrics
        cells = [markdown_text(r.variant.label), *(markdown_text(vals[k]) for k in keys)]
        cells += [_shown(k, m.get(k)) for k, _ in TABLE_METRICS]
        lines.append("| " + " | ".join(cells) + " |")
        row = {"variant": r.variant.label, "scenario": m.get("scenario"), "solver": m.get("solver")}
        row.update(vals)
        row.update({k: m.get(k) for k, _ in TABLE_METRICS})
        row["stop_reason"] = r.stop_reason
        rows.append(row)
    return "\n".join(lines) + "\n", rows


def write_table(
    results: Sequence[VariantResult],
    out: Path,
    stem: str = "compare",
    extra: Sequence[Mapping[str, Any]] | None = None,
) -> tuple[Path, Path]:
    """Write ``<stem>.md`` and ``<stem>.csv`` into ``out`` (see :func:`metrics_table`)."""
    md, rows = metrics_table(results, extra)
    md_path, csv_path = out / f"{stem}.md", out / f"{stem}.csv"
    notes = [
        f"- {markdown_text(r.variant.label)}: {markdown_text(r.stop_reason)}"
        for r in results
        if r.stop_reason
    ]
    md_path.write_text(md + ("\nStopped runs:\n" + "\n".join(notes) + "\n" if notes else ""))
    with csv_path.open("w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    return md_path, csv_path


def overlay(results: Sequence[VariantResult], out: Path) -> list[Path]:
    """Overlaid figures of the variants, one PNG per quantity (:mod:`wbc.viz.figures`)."""
    from wbc.viz.figures import overlay_figures

    runs: Mapping[str, Any] = {r.variant.label: r.columns for r in results}
    return overlay_figures(runs, out)


def variants_from_args(args: argparse.Namespace) -> list[Variant]:
    """The variants of ``wbc compare`` (solvers x stacks, or the scenario alone)."""
    solvers = [s.strip() for s in args.solvers.split(",") if s.strip()] if args.solvers else [None]
    stacks = [s.strip() for s in args.stacks.split(",") if s.strip()] if args.stacks else [None]
    base = tuple(args.set)
    out = []
    for stack in stacks:
        for solver in solvers:
            parts = [p for p in (stack, solver) if p]
            label = "-".join(parts) if parts else "run"
            extra = (f"controller.stack={stack}",) if stack else ()
            out.append(Variant(label, args.scenario, extra + base, solver))
    return out


def _cmd_compare(args: argparse.Namespace) -> int:
    variants = variants_from_args(args)
    out = Path(args.out)
    print(f"comparing {len(variants)} variants of {args.scenario} into {out}", file=sys.stderr)
    results = run_variants(
        variants,
        out,
        jobs=args.jobs,
        scheduler=args.scheduler,
        resume=not args.fresh,
        log=stderr_log,
    )
    md, csv_path = write_table(results, out)
    figures = overlay(results, out)
    from wbc.studies.report import write_study_report

    report = write_study_report(out, f"Comparison of {args.scenario}", args.scenario)
    print(md.read_text())
    print(f"table: {md} and {csv_path}" + (f"; {len(figures)} figures" if figures else ""))
    print(f"report: {report}")
    failed = [r for r in results if r.status in ("error", "lost")]
    return EXIT_RUNS_FAILED if failed else EXIT_OK
