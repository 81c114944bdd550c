"""The execution layer of every multi-run command: runs as tasks on a Dask client.

:func:`run_study` takes the tasks of a study (:class:`wbc.studies.task.RunTask`), skips those
whose results are already in ``DIR/results.parquet`` (same run id, same key: the SHA-256 of the
resolved scenario), submits the others to the cluster (:mod:`wbc.studies.cluster`), writes
each finished run into the dataset (:mod:`wbc.studies.dataset`) and reports progress
(:mod:`wbc.studies.progress`). Nothing is lost: a run that raises or ends in a safety stop is
a row with its reason; a worker that dies has its run rescheduled by the scheduler; Ctrl-C
cancels the runs, stops the local cluster and leaves a dataset of what finished.
"""

from __future__ import annotations

import json
import os
import time
import uuid
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from wbc.core.errors import WbcError
from wbc.studies.cluster import open_client
from wbc.studies.dataset import FILE_NAME, META_FIRST, META_LAST, ResultsWriter, read_rows
from wbc.studies.progress import StudyProgress
from wbc.studies.task import RunTask
from wbc.studies.worker import FINISHED, error_row, execute

RETRIES = 2
"""Dask ``retries`` of a task that fails outside its run (a run's own exception is a row)."""


@dataclass
class Outcome:
    """A run of a study once finished (now or by an earlier invocation).

    Attributes:
        task: the run.
        row: its dataset row.
        metrics: its metrics as in ``metrics.json`` (empty if it raised).
        columns: its time series if the task asked for them and they exist, else None.
        computed: computed by this invocation (False: taken from the dataset).
    """

    task: RunTask
    row: dict[str, Any]
    metrics: dict[str, Any]
    columns: Any = field(default=None, repr=False)
    computed: bool = True

    @property
    def status(self) -> str:
        """``completed``, ``stopped``, ``error`` or ``lost``."""
        return str(self.row.get("status"))

    @property
    def stop_reason(self) -> str | None:
        """The safety stop or the error, None for a completed run."""
        return self.row.get("stop_reason")


@dataclass
class StudyRun:
    """The outcome of :func:`run_study`.

    Attributes:
        outcomes: one per task, in the tasks' order.
        computed: runs computed by this invocation.
        reused: runs taken from the dataset.
        dataset: the dataset file, or None.
        compute_s: wall time from the first submission to the last result [s].
        cluster_s: wall time to start (or reach) the cluster [s].
        workers: workers of the cluster when the study started.
    """

    outcomes: list[Outcome]
    computed: int
    reused: int
    dataset: Path | None
    compute_s: float = 0.0
    cluster_s: float = 0.0
    workers: int = 0


def _relative(run_dir: str | None, root: Path | None) -> str | None:
    if run_dir is None or root is None:
        return run_dir
    try:
        return Path(os.path.relpath(run_dir, root.resolve())).as_posix()
    except ValueError:  # another drive
        return run_dir


def _reusable(row: dict[str, Any] | None, task: RunTask) -> bool:
    if row is None or row.get("key") != task.key or row.get("status") not in FINISHED:
        return False
    if task.run_dir is not None and row.get("status") != "error":
        return (Path(task.run_dir) / "metrics.json").is_file()
    return True


def _reused_outcome(task: RunTask, row: dict[str, Any]) -> Outcome:
    metrics: dict[str, Any] = {}
    run_dir = Path(task.run_dir) if task.run_dir is not None else None
    if run_dir is not None and (run_dir / "metrics.json").is_file():
        metrics = json.loads((run_dir / "metrics.json").read_text())
    elif row.get("status") != "error":
        skip = set(META_FIRST) | set(META_LAST) | set(task.values)
        metrics = {k: v for k, v in row.items() if k not in skip}
        metrics["stop_reason"] = row.get("stop_reason")
        metrics["wall_s"] = row.get("wall_s")
    columns = None
    if task.return_columns and run_dir is not None and (run_dir / "timeseries.parquet").is_file():
        from wbc.core.timeseries import read_parquet

        columns = read_parquet(run_dir / "timeseries.parquet")
    return Outcome(task, row, metrics, columns, computed=False)


def _lost_outcome(task: RunTask, exc: BaseException | None) -> Outcome:
    reason = f"lost: {type(exc).__name__}: {exc}" if exc is not None else "lost: cancelled"
    return Outcome(task, error_row(task, "lost", reason, None, 0.0), {}, None)


def run_study(
    tasks: Sequence[RunTask],
    out: Path | None,
    *,
    scheduler: str | None = None,
    jobs: int | None = None,
    resume: bool = True,
    progress: bool = True,
    log: Callable[[str], None] | None = None,
) -> StudyRun:
    """Run the tasks on a Dask cluster, resuming from ``out/results.parquet``.

    Args:
        tasks: the runs (run ids must be distinct).
        out: the study's directory (``results.parquet`` is written there); None keeps the
            results in memory only (no dataset, no resume).
        scheduler: address of an existing scheduler; None starts a local cluster.
        jobs: workers of the local cluster (default one per core).
        resume: skip the runs already in the dataset (False computes all of them again).
        progress: report each finished run (a bar on a terminal).
        log: receives the lines about the cluster and the resume (None: silent).

    Returns:
        Every run's outcome, in the order of ``tasks``.

    Raises:
        WbcError: repeated run ids, bad cluster options, an unreadable dataset.
        KeyboardInterrupt: Ctrl-C; the dataset holds the runs finished until then.
    """
    ids = [t.run_id for t in tasks]
    if len(set(ids)) != len(ids):
        raise WbcError(f"run ids must be distinct, got {ids}")
    say = log if log is not None else (lambda line: None)
    path = None if out is None else Path(out) / FILE_NAME
    old = read_rows(path) if path is not None and resume else []
    old_by_id = {str(r.get("run_id")): r for r in old}
    outcomes: dict[str, Outcome] = {}
    for t in tasks:
        row = old_by_id.get(t.run_id)
        if _reusable(row, t):
            outcomes[t.run_id] = _reused_outcome(t, row)  # type: ignore[arg-type]
    reused = len(outcomes)
    keys = {(t.run_id, t.key) for t in tasks}
    stale = sum((str(r.get("run_id")), r.get("key")) not in keys for r in old)
    writer = None
    if path is not None:
        writer = ResultsWriter(path, ids, [o.row for o in outcomes.values()])
    if old:
        note = f"; {stale} row(s) of other settings replaced" if stale else ""
        rest = len(tasks) - reused
        what = "nothing to compute" if rest == 0 else f"computing the other {rest}"
        say(f"resume: {reused} of {len(tasks)} runs already in {path}{note}; {what}")
    for t in tasks:  # declarations that failed in the client: rows at once
        if t.run_id not in outcomes and t.client_error is not None:
            row = error_row(t, "error", t.client_error, None, 0.0)
            outcomes[t.run_id] = Outcome(t, row, {})
            if writer is not None:
                writer.put(row)
    todo = [t for t in tasks if t.run_id not in outcomes]
    if todo and writer is not None:  # import the dataset's writer now, not among the runs
        import pandas  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    bar = StudyProgress(len(tasks) - reused, enabled=progress)
    for t in tasks:
        if t.client_error is not None and outcomes[t.run_id].computed:
            bar.update(outcomes[t.run_id].row)
    study = StudyRun([], 0, reused, path)
    try:
        if todo:
            _compute(todo, outcomes, writer, bar, study, out, scheduler, jobs, say)
    except KeyboardInterrupt:
        bar.close()
        if writer is not None:
            writer.flush(force=True)
            say(f"interrupted: the {len(writer.rows)} runs finished are in {path}")
        raise
    finally:
        bar.close()
        if writer is not None:
            writer.flush(force=True)
    study.outcomes = [outcomes[i] for i in ids]
    study.computed = sum(o.computed for o in study.outcomes)
    return study


def _compute(todo, outcomes, writer, bar, study, out, scheduler, jobs, say) -> None:
    from distributed import as_completed

    t0 = time.perf_counter()
    with open_client(scheduler, jobs, say) as client:
        study.cluster_s = time.perf_counter() - t0
        study.workers = len(client.nthreads())
        token = uuid.uuid4().hex[:8]
        t1 = time.perf_counter()
        futures = {}
        for t in todo:
            fut = client.submit(
                execute, t, key=f"wbc-{t.run_id}-{token}", pure=False, retries=RETRIES
            )
            futures[fut] = t
        root = None if out is None else Path(out)
        try:
            for fut in as_completed(list(futures)):
                t = futures.pop(fut)
                if fut.status == "finished":
                    result = fut.result()
                    result["row"]["run_dir"] = _relative(result["row"].get("run_dir"), root)
                    outcome = Outcome(t, result["row"], result["metrics"], result["columns"])
                else:
                    exc = fut.exception() if fut.status == "error" else None
                    outcome = _lost_outcome(t, exc)
                fut.release()
                outcomes[t.run_id] = outcome
                if writer is not None:
                    writer.put(outcome.row)
                    writer.flush()
                bar.update(outcome.row)
        except KeyboardInterrupt:
            client.cancel(list(futures))
            raise
        finally:
            study.compute_s = time.perf_counter() - t1
