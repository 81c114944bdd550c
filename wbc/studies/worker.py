"""What a worker does with a run: load the scenario text, run it, write it, return its row.

:func:`execute` is the only function sent to the workers. It never raises for a run: a run
that raises is returned as a row whose ``status`` is ``error`` (the exception in
``stop_reason``, its traceback in ``error``), a run that ends in a safety stop as ``stopped``.
Only the death of the worker itself escapes, and the scheduler then gives the run to another
worker.
"""

from __future__ import annotations

import json
import socket
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

from wbc.studies.task import RunTask

STATUSES = ("completed", "stopped", "error", "lost")
"""``status`` of a row: ran to the end; ended in a safety stop; raised; its worker died (or
the cluster went away) every time it was tried, so it is computed again on the next
invocation."""

FINISHED = ("completed", "stopped", "error")
"""Statuses of the runs a resumed study does not compute again (runs are deterministic)."""

TRACEBACK_LINES = 12
"""Lines of the traceback kept in the ``error`` column of a run that raised."""


def flat_value(value: Any) -> Any:
    """A metric as a dataset cell: scalars as they are, lists and mappings as JSON text."""
    if value is None or isinstance(value, bool | int | float | str):
        return value
    if hasattr(value, "item") and getattr(value, "ndim", 1) == 0:  # a numpy scalar
        return value.item()
    return json.dumps(value, default=str)


def base_row(task: RunTask) -> dict[str, Any]:
    """The first columns of a run's row: its id, its values (by dotted path), its status."""
    row: dict[str, Any] = {"run_id": task.run_id, "status": None, "stop_reason": None}
    row.update(task.values)
    return row


def error_row(task: RunTask, status: str, reason: str, detail: str | None, wall_s: float):
    """The row of a run that raised (``error``) or was lost (``lost``)."""
    row = base_row(task)
    row.update(status=status, stop_reason=reason, error=detail, wall_s=wall_s)
    row.update(task_wall_s=wall_s, worker=None, key=task.key, run_dir=None)
    return row


def _worker_name() -> str:
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):  # not on a Dask worker (called in-process)
        return socket.gethostname()


def execute(task: RunTask) -> dict[str, Any]:
    """Run one task (on a worker) and return ``{"row", "metrics", "columns"}``.

    Args:
        task: the run (its resolved scenario text and where to write it).

    Returns:
        ``row``: the dataset row (see :mod:`wbc.studies.dataset`); ``metrics``: the run's
        metrics as in ``metrics.json`` (empty for a run that raised); ``columns``: the time
        series when ``task.return_columns``, else None.
    """
    from wbc.runs.scenario import load_scenario

    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="wbc-run-") as tmp:
        # the scenario is read from the run directory when there is one (an error names a file
        # that is there to read and to run again), else from a temporary file
        folder = Path(task.run_dir) if task.run_dir is not None else Path(tmp)
        path = folder / "scenario.yaml"
        try:
            if task.run_dir is not None:
                from wbc.runs.rundir import start_run_dir

                start_run_dir(folder, task.scenario_text)
            else:
                path.write_text(task.scenario_text, encoding="utf-8")
            scenario = load_scenario(path)
            from wbc.runs.runner import run

            record = run(scenario, progress=False)
            if task.run_dir is not None:
                from wbc.viz.artifacts import write_run

                write_run(record, task.run_dir, task.artifacts)
        except Exception as exc:
            wall = time.perf_counter() - t0
            shown = str(path) if task.run_dir is not None else f"<{task.run_id}>/scenario.yaml"
            lines = traceback.format_exception(exc)
            detail = "".join(lines[-TRACEBACK_LINES:]).rstrip().replace(str(path), shown)
            reason = f"{type(exc).__name__}: {exc}".replace(str(path), shown)
            row = error_row(task, "error", reason, detail, wall)
            row.update(worker=_worker_name(), run_dir=task.run_dir)
            return {"row": row, "metrics": {}, "columns": None}
    metrics = dict(record.metrics)
    row = base_row(task)
    row["status"] = "completed" if record.stop is None else "stopped"
    row["stop_reason"] = record.stop_reason
    for k, v in metrics.items():
        if k in ("stop_reason", "wall_s"):
            continue
        row[k if k not in row else f"metric.{k}"] = flat_value(v)
    row.update(error=None, wall_s=float(record.wall_s), task_wall_s=time.perf_counter() - t0)
    row.update(worker=_worker_name(), key=task.key)
    row["run_dir"] = task.run_dir
    columns = record.columns if task.return_columns else None
    return {"row": row, "metrics": metrics, "columns": columns}
