"""``wbc sweep``: one scenario over a grid of parameter values, run in parallel processes.

``wbc sweep SCENARIO --vary dotted.path=v1,v2,... [--vary ...] [--set PATH=VALUE] [--jobs N |
--scheduler ADDRESS] --out DIR`` runs every combination of the varied values (the Cartesian
product of the ``--vary`` options, each value parsed as YAML like ``--set``) as a complete run
directory ``DIR/<label>/``, each a task on a Dask cluster (:mod:`wbc.studies`), then writes

- ``DIR/sweep.md`` and ``DIR/sweep.csv``: one row per variant, the varied values and the metrics;
- ``DIR/results.parquet``: the same as a dataset (:mod:`wbc.studies.dataset`); a variant
  already there is not run again (``--fresh`` runs it anyway);
- ``DIR/summary.md`` and ``DIR/summary.csv``: per value of each varied path, the fraction of
  runs that succeed by ``--success`` with its Wilson interval and the metrics' statistics
  (:mod:`wbc.studies.summary`), and ``DIR/metrics_vs_<path>.png``;
- ``DIR/overlay_<quantity>.png``: the variants overlaid, one figure per quantity
  (:func:`wbc.viz.figures.overlay_figures`);
- ``DIR/report.html``: all of it on one self-contained page (:mod:`wbc.viz.report`);
- the figures packs register in :data:`wbc.studies.registry.SWEEP_FIGURES`, for runs that have
  their columns (Gierlak 2021's Fig. 14, ``DIR/fig14.png`` and ``DIR/fig14.csv``, for runs of
  the ``cooperative_force`` task).

Variants are deterministic, so the results do not depend on ``--jobs`` or the cluster.
"""

from __future__ import annotations

import argparse
import contextlib
import itertools
import re
import sys
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from wbc.core.errors import OptionError, ScenarioError
from wbc.core.exit_codes import EXIT_OK, EXIT_RUNS_FAILED, EXIT_SAFETY_STOP
from wbc.core.safe_yaml import excerpt, parse_yaml
from wbc.studies.cluster import stderr_log
from wbc.studies.compare import Variant, VariantResult, run_variants, write_table


class SweepError(OptionError):
    """A bad ``--vary`` specification."""

    option = "--vary"


@dataclass(frozen=True)
class Axis:
    """One varied parameter: a dotted path of the scenario and its values (parsed YAML)."""

    path: str
    values: tuple[Any, ...]

    @property
    def name(self) -> str:
        """The last segment of the path without indices, e.g. ``w_delta``."""
        return re.sub(r"\[-?\d+\]", "", self.path.rsplit(".", 1)[-1])


def parse_vary(text: str) -> Axis:
    """Parse ``dotted.path=v1,v2,...`` (each value YAML, e.g. ``0``, ``1e4``, ``hqp``, ``true``).

    A value YAML reads as a string but Python as a float (``1e4``) is the float.

    Raises:
        SweepError: no ``=``, an empty path, no value, a repeated value, or a value that is not
            a scalar.
    """
    if "=" not in text:
        raise SweepError(text, "expected dotted.path=v1,v2,...")
    path, _, values_text = text.partition("=")
    path = path.strip()
    if not path:
        raise SweepError(text, "the path before '=' is empty")
    raw = [v.strip() for v in values_text.split(",")]
    if not any(raw):
        raise SweepError(text, "no values after '='")
    if any(not v for v in raw):
        raise SweepError(text, "an empty value between commas")
    values = []
    for v in raw:
        try:
            value = parse_yaml(v, "<vary>")
        except ScenarioError as exc:
            raise SweepError(text, f"value {excerpt(v)} is not valid YAML: {exc.cause}") from None
        if isinstance(value, dict | list):
            raise SweepError(text, f"value {v!r} is not a scalar")
        if isinstance(value, str):  # YAML 1.1 reads 1e4 as a string: take it as the number
            with contextlib.suppress(ValueError):
                value = float(value)
        values.append(value)
    if len(set(map(repr, values))) != len(values):
        raise SweepError(text, f"values repeated: {raw}")
    return Axis(path, tuple(values))


def _label_value(value: Any) -> str:
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))
    return str(value)


def build_variants(
    scenario: str, axes: Sequence[Axis], overrides: Sequence[str] = ()
) -> list[tuple[Variant, dict[str, Any]]]:
    """Every combination of the axes' values as a :class:`wbc.studies.compare.Variant`.

    Args:
        scenario: scenario name or path.
        axes: the varied parameters (their paths must differ).
        overrides: ``dotted.path=value`` applied to every variant before the varied values.

    Returns:
        ``(variant, {path: value})`` pairs, in the order of the product (last axis fastest).
    """
    if not axes:
        raise SweepError("", "give at least one --vary")
    paths = [a.path for a in axes]
    if len(set(paths)) != len(paths):
        raise SweepError(", ".join(paths), "a path is varied twice")
    out = []
    for combo in itertools.product(*(a.values for a in axes)):
        assignments = [f"{a.path}={yaml.safe_dump(v, default_flow_style=True).strip()}"
                       for a, v in zip(axes, combo, strict=True)]  # fmt: skip
        assignments = [s.removesuffix("\n...") for s in assignments]
        label = ",".join(f"{a.name}={_label_value(v)}" for a, v in zip(axes, combo, strict=True))
        label = re.sub(r"[^A-Za-z0-9_.,=+-]+", "_", label)
        variant = Variant(label, scenario, tuple(overrides) + tuple(assignments))
        out.append((variant, dict(zip(paths, combo, strict=True))))
    return out


def run_sweep(
    scenario: str,
    axes: Sequence[Axis],
    out: Path,
    jobs: int | None = None,
    overrides: Sequence[str] = (),
    quantities: Sequence[str] | None = None,
    progress: bool = True,
    *,
    scheduler: str | None = None,
    resume: bool = True,
    success: str = "completed",
    log: Callable[[str], None] | None = None,
) -> tuple[list[VariantResult], list[Path]]:
    """Run the sweep and write its table, summary and figures (see the module docstring).

    Args:
        scenario: scenario name or path.
        axes: varied parameters.
        out: output directory (created).
        jobs: worker processes of the local Dask cluster (default: one per core).
        overrides: applied to every variant.
        quantities: extra quantities to overlay besides the defaults of
            :func:`wbc.viz.figures.overlay_figures`.
        progress: one line per finished variant on stderr.
        scheduler: address of an existing Dask scheduler instead of a local cluster.
        resume: reuse the variants already in ``out/results.parquet``.
        success: the success criterion of the summary (:mod:`wbc.studies.criterion`).
        log: receives the lines about the cluster and the resume (None: silent).

    Returns:
        The results (in variant order) and the files written besides the run directories.

    Raises:
        WbcError: bad input (checked for every variant before any run starts).
    """
    from wbc.studies.criterion import Criterion

    criterion = Criterion(success)  # a syntax error before any run
    pairs = build_variants(scenario, axes, overrides)
    variants = [v for v, _ in pairs]
    values = [vals for _, vals in pairs]
    results = run_variants(
        variants,
        Path(out),
        jobs=jobs,
        progress=progress,
        scheduler=scheduler,
        resume=resume,
        values=values,
        log=log,
        study="sweep",
    )
    files = list(write_table(results, Path(out), "sweep", values))
    runs = {r.variant.label: r.columns for r in results}
    from wbc.studies.registry import SWEEP_FIGURES
    from wbc.viz.figures import DEFAULT_OVERLAY_QUANTITIES, overlay_figures

    pack_figures = [figure() for _, figure in SWEEP_FIGURES.items()]
    wanted = list(DEFAULT_OVERLAY_QUANTITIES)
    wanted += [q for f in pack_figures for q in f.quantities if q not in wanted]
    wanted += list(quantities or [])
    files += overlay_figures(runs, Path(out), wanted)
    for figure in pack_figures:
        files += figure.write(runs, Path(out))
    files += write_sweep_summary(results, values, axes, criterion, Path(out), str(scenario))
    from wbc.studies.report import write_study_report

    title = f"Sweep of {scenario}: {len(results)} runs"
    files.append(write_study_report(out, title, str(scenario), [a.path for a in axes]))
    return results, files


def write_sweep_summary(
    results: Sequence[VariantResult],
    values: Sequence[Mapping[str, Any]],
    axes: Sequence[Axis],
    criterion: Any,
    out: Path,
    scenario: str,
) -> list[Path]:
    """``summary.md``/``summary.csv`` per value of each axis and the metrics against each axis.

    See :mod:`wbc.studies.summary` and :mod:`wbc.studies.figures`.
    """
    from wbc.studies.figures import metric_figures
    from wbc.studies.summary import (
        DEFAULT_METRICS,
        Grouping,
        numeric_metrics,
        summarize,
        write_summary,
    )
    from wbc.studies.worker import flat_value

    rows = []
    for r, vals in zip(results, values, strict=True):
        row: dict[str, Any] = {
            "run_id": r.variant.label,
            "status": r.status,
            "stop_reason": r.stop_reason,
            **vals,
        }
        for k, v in r.metrics.items():
            if k not in row:
                row[k] = flat_value(v)
        rows.append(row)
    paths = [a.path for a in axes]
    if any(r.status in ("completed", "stopped") for r in results):
        criterion.check_names({k for row in rows for k in row})
    metrics = numeric_metrics(rows, paths)
    md_metrics = [m for m in DEFAULT_METRICS if m in metrics]
    md_metrics += [m for m in sorted(criterion.names) if m in metrics and m not in md_metrics]
    summary = summarize(rows, [Grouping(p) for p in paths], criterion, metrics)
    title = f"Sweep of {scenario}: {len(rows)} runs"
    files = list(write_summary(out, title, summary, criterion, md_metrics))
    files += metric_figures(rows, paths, metrics, criterion, out)
    return files


def _cmd_sweep(args: argparse.Namespace) -> int:
    axes = [parse_vary(v) for v in args.vary]
    out = Path(args.out)
    quantities = (
        [q.strip() for q in args.quantities.split(",") if q.strip()] if args.quantities else None
    )
    n = int(np.prod([len(a.values) for a in axes])) if axes else 0
    print(f"sweeping {args.scenario} over {n} variants into {out}", file=sys.stderr)
    results, files = run_sweep(
        args.scenario,
        axes,
        out,
        args.jobs,
        args.set,
        quantities,
        scheduler=args.scheduler,
        resume=not args.fresh,
        success=args.success,
        log=stderr_log,
    )
    print((out / "sweep.md").read_text())
    print(f"{len(results)} runs; files: " + ", ".join(p.name for p in files))
    if any(r.status in ("error", "lost") for r in results):
        return EXIT_RUNS_FAILED
    return EXIT_OK if all(r.stop_reason is None for r in results) else EXIT_SAFETY_STOP
