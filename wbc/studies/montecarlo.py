"""``wbc montecarlo``: a robustness study, one scenario over sampled values, on a Dask cluster.

``wbc montecarlo SCENARIO --runs N --sample PATH=DIST [--sample ...] [--set PATH=VALUE]
[--seed S] [--success EXPR] --out DIR`` draws the values of every run (:mod:`.sampling`),
runs them on a local or existing cluster (:mod:`.execute`) and writes into ``DIR``:

- ``results.parquet``: one row per run (:mod:`.dataset`);
- ``summary.md`` and ``summary.csv``: per bin of each sampled value (per value of a
  ``choice``), the fraction of runs that succeed with its Wilson interval and the metrics'
  statistics (:mod:`.summary`);
- ``metrics_vs_<path>.png``: each metric against each sampled value (:mod:`.figures`);
- ``runs/<run_id>/``: each run's directory (``scenario.yaml``, ``timeseries.parquet``,
  ``metrics.json``; figures and replay with ``--artifacts``), unless ``--no-timeseries``;
- ``study.yaml``: the study's declaration;
- ``report.html``: all of it on one self-contained page (:mod:`wbc.viz.report`).

Running it again with the same ``--out`` computes only the runs that are not in
``results.parquet`` yet.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from wbc.core.defaults import DEFAULT_SUCCESS
from wbc.core.errors import ScenarioError, WbcError
from wbc.core.exit_codes import EXIT_OK, EXIT_RUNS_FAILED
from wbc.studies.cluster import check_cluster_options, stderr_log
from wbc.studies.criterion import Criterion
from wbc.studies.execute import StudyRun, run_study
from wbc.studies.sampling import (
    Sample,
    SampleError,
    check_samples,
    draw_run,
    override,
    parse_sample,
)
from wbc.studies.task import RunTask, failed_task, make_task


@dataclass
class MonteCarloStudy:
    """A Monte-Carlo study's declaration.

    Attributes:
        scenario: scenario name or path.
        samples: the sampled values.
        runs: number of runs.
        seed: seed of the draws (>= 0).
        overrides: ``--set`` assignments of every run (before the sampled values).
        success: the success criterion (:mod:`wbc.studies.criterion`).
        bins: bins of a sampled number in the summary.
        metrics: metrics of ``summary.md`` (None: the defaults the runs have).
        timeseries: write each run's directory.
        artifacts: with figures and replay (slow for large studies).
    """

    scenario: str
    samples: Sequence[Sample]
    runs: int
    seed: int = 0
    overrides: Sequence[str] = ()
    success: str = DEFAULT_SUCCESS
    bins: int = 5
    metrics: Sequence[str] | None = None
    timeseries: bool = True
    artifacts: bool = False
    values: list[dict[str, Any]] = field(default_factory=list, repr=False)

    def declaration(self) -> dict[str, Any]:
        """The study as written to ``study.yaml``."""
        return {
            "scenario": str(self.scenario),
            "runs": self.runs,
            "seed": self.seed,
            "samples": {s.path: str(s.dist) for s in self.samples},
            "set": list(self.overrides),
            "success": self.success,
        }


def _structural(exc: ScenarioError) -> bool:
    """An error no value can cure: an unknown key or a place that does not exist."""
    return exc.file == "<override>" or exc.cause.startswith("unknown key")


def plan(study: MonteCarloStudy, out: Path | None) -> list[RunTask]:
    """Draw every run's values and load its scenario (in the client).

    A run whose values make the scenario invalid (a negative stiffness) becomes a task that is
    recorded with its error, not run.

    Raises:
        WbcError: a bad base scenario or ``--set``, a sampled path that does not exist, bad
            ``--runs`` or ``--seed``.
    """
    from wbc.runs.scenario import load_scenario
    from wbc.runs.session import Session

    check_samples(study.samples)
    if study.runs < 1:
        raise WbcError(f"--runs must be >= 1, got {study.runs}")
    if study.seed < 0:
        raise WbcError(f"--seed must be >= 0, got {study.seed}")
    if study.bins < 1:
        raise WbcError(f"--bins must be >= 1, got {study.bins}")
    Session(load_scenario(study.scenario, list(study.overrides)))  # fail early on the base
    width = max(4, len(str(study.runs - 1)))
    tasks = []
    study.values = []
    for i in range(study.runs):
        run_id = f"run-{i:0{width}d}"
        values = draw_run(study.samples, study.seed, i)
        study.values.append(values)
        assignments = list(study.overrides) + [override(p, v) for p, v in values.items()]
        try:
            scenario = load_scenario(study.scenario, assignments)
        except ScenarioError as exc:
            if _structural(exc):
                which = next((s for s in study.samples if exc.path.startswith(s.path)), None)
                text = f"{which.path}={which.dist}" if which else exc.path
                raise SampleError(text, str(exc)) from exc
            error = f"{type(exc).__name__}: {exc}"
            tasks.append(failed_task(run_id, study.scenario, assignments, error, values))
            continue
        run_dir = None if out is None or not study.timeseries else Path(out) / "runs" / run_id
        tasks.append(make_task(run_id, scenario, values, run_dir, study.artifacts))
    return tasks


def report(study: MonteCarloStudy, result: StudyRun, out: Path) -> list[Path]:
    """Write the summary and the figures of a finished study.

    Returns:
        The files written.

    Raises:
        WbcError: a name of ``--success`` or ``--metrics`` that no run has (the dataset is
            written: run again with another criterion, nothing is recomputed).
    """
    from wbc.core.errors import UnknownName
    from wbc.studies.figures import metric_figures
    from wbc.studies.summary import (
        DEFAULT_METRICS,
        grouping_for,
        numeric_metrics,
        summarize,
        write_summary,
    )

    rows = [o.row for o in result.outcomes]
    criterion = Criterion(study.success)
    paths = [s.path for s in study.samples]
    known = {k for r in rows for k in r}
    if any(r.get("status") in ("completed", "stopped") for r in rows):
        criterion.check_names(known)
    metrics = numeric_metrics(rows, paths)
    if study.metrics is not None:
        for m in study.metrics:
            if m not in metrics:
                raise UnknownName("metric", m, metrics)
        md_metrics = list(study.metrics)
    else:
        md_metrics = [m for m in DEFAULT_METRICS if m in metrics]
        md_metrics += [m for m in sorted(criterion.names) if m in metrics and m not in md_metrics]
    groupings = []
    for s in study.samples:
        g = grouping_for(s.path, s.dist, [r.get(s.path) for r in rows], study.bins)
        if g is not None:
            groupings.append(g)
    summary = summarize(rows, groupings, criterion, metrics)
    title = f"Monte-Carlo study of {study.scenario}: {study.runs} runs, seed {study.seed}"
    files = list(write_summary(out, title, summary, criterion, md_metrics))
    drawn = [s.path for s in study.samples if s.dist.kind != "seed"]
    log_x = [s.path for s in study.samples if s.dist.kind == "loguniform"]
    files += metric_figures(rows, drawn, metrics, criterion, out, log_x)
    from wbc.studies.report import write_study_report

    files.append(write_study_report(out, title, str(study.scenario), paths))
    return files


def run_montecarlo(
    study: MonteCarloStudy,
    out: Path,
    *,
    scheduler: str | None = None,
    jobs: int | None = None,
    resume: bool = True,
    progress: bool = True,
    log=stderr_log,
) -> tuple[StudyRun, list[Path]]:
    """Plan, run and report a study (see the module docstring).

    Returns:
        The runs and the files written besides the dataset and the run directories.
    """
    check_cluster_options(scheduler, jobs)
    Criterion(study.success)  # a syntax error before any run
    tasks = plan(study, out)
    from wbc.runs.rundir import claim_study_dir

    claim_study_dir(out, "montecarlo")
    (out / "study.yaml").write_text(yaml.safe_dump(study.declaration(), sort_keys=False))
    result = run_study(
        tasks, out, scheduler=scheduler, jobs=jobs, resume=resume, progress=progress, log=log
    )
    return result, report(study, result, out)


def study_from_args(args: argparse.Namespace) -> MonteCarloStudy:
    """The study of ``wbc montecarlo``'s arguments."""
    metrics = [m.strip() for m in args.metrics.split(",") if m.strip()] if args.metrics else None
    return MonteCarloStudy(
        scenario=args.scenario,
        samples=[parse_sample(s) for s in args.sample],
        runs=args.runs,
        seed=args.seed,
        overrides=tuple(args.set),
        success=args.success,
        bins=args.bins,
        metrics=metrics,
        timeseries=not args.no_timeseries,
        artifacts=args.artifacts,
    )


def _cmd_montecarlo(args: argparse.Namespace) -> int:
    study = study_from_args(args)
    out = Path(args.out)
    print(f"Monte-Carlo study of {args.scenario}: {study.runs} runs into {out}", file=sys.stderr)
    result, files = run_montecarlo(
        study, out, scheduler=args.scheduler, jobs=args.jobs, resume=not args.fresh
    )
    print((out / "summary.md").read_text())
    counts = {
        s: sum(o.status == s for o in result.outcomes)
        for s in ("completed", "stopped", "error", "lost")
    }
    print(
        f"{len(result.outcomes)} runs ({result.computed} computed, {result.reused} from "
        f"earlier): {counts['completed']} completed, {counts['stopped']} stopped, "
        f"{counts['error']} raised, {counts['lost']} lost"
    )
    if result.computed and result.compute_s:
        print(
            f"compute: {result.compute_s:.1f} s on {result.workers} worker(s), cluster start "
            f"{result.cluster_s:.1f} s"
        )
    print(f"dataset: {result.dataset}; files: " + ", ".join(p.name for p in files))
    return EXIT_RUNS_FAILED if counts["error"] or counts["lost"] else EXIT_OK
