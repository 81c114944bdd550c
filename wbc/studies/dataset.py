"""The results of a study: one Parquet file, ``DIR/results.parquet``, one row per run.

Columns, in order:

- ``run_id``: the run's name (its run directory is ``run_dir``);
- ``status``: ``completed``, ``stopped`` (a safety stop), ``error`` (the run raised) or
  ``lost`` (its worker died every time it was tried); ``stop_reason``: the safety stop or the
  exception, None for a completed run;
- the varied or sampled values, one column per dotted path
  (``plant.model_error.jacobian_error``);
- every metric of ``metrics.json`` (lists as JSON text; a metric that has the name of a value
  column is ``metric.<name>``);
- ``error``: the traceback of a run that raised; ``wall_s`` [s]: wall time of the closed loop
  (of the whole attempt for a run that raised); ``task_wall_s`` [s]: wall time on the worker,
  loading and writing included; ``worker``: its address; ``key``: SHA-256 of the resolved
  scenario; ``run_dir``: the run directory relative to ``DIR`` (None without one).

The file is rewritten whole (to a temporary name, then renamed) as runs finish, at most every
:data:`FLUSH_INTERVAL_S` (or ten times the last rewrite's duration, so that the client of a
large study does not take the workers' cores), and at the end, Ctrl-C included: whatever
happens, it is a complete Parquet file of the runs finished so far, readable by
``pandas.read_parquet`` and ``dask.dataframe.read_parquet``.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from wbc.core.errors import WbcError

FILE_NAME = "results.parquet"
"""The dataset's file name inside the study's output directory."""

FLUSH_INTERVAL_S = 1.0
"""Shortest time between two rewrites of the dataset while runs finish [s]."""

META_FIRST = ("run_id", "status", "stop_reason")
"""Columns before the values and metrics."""

META_LAST = ("error", "wall_s", "task_wall_s", "worker", "key", "run_dir")
"""Columns after the metrics."""


def _is_missing(value: Any) -> bool:
    return value is None or (isinstance(value, float) and math.isnan(value))


def to_frame(rows: Sequence[Mapping[str, Any]]):
    """The rows as a ``pandas.DataFrame`` that Parquet can store.

    Columns are ordered as described in the module docstring; a column whose values are of
    mixed kinds (a ``choice`` of a number and a name) is stored as text.
    """
    import pandas as pd

    names: list[str] = list(META_FIRST)
    for row in rows:
        names += [k for k in row if k not in names and k not in META_LAST]
    names += list(META_LAST)
    frame = pd.DataFrame.from_records(
        [{k: row.get(k) for k in names} for row in rows], columns=names
    )
    for name in frame.columns:
        values = [v for v in frame[name] if not _is_missing(v)]
        kinds = {type(v) for v in values}
        if kinds <= {int, float} or len(kinds) <= 1:
            continue
        frame[name] = [None if _is_missing(v) else str(v) for v in frame[name]]
    return frame


def read_rows(path: str | Path) -> list[dict[str, Any]]:
    """The rows of a dataset file (missing values as None); none if there is no file.

    Raises:
        WbcError: the file exists but is not a readable Parquet file.
    """
    path = Path(path)
    if not path.exists():
        return []
    import pandas as pd

    try:
        frame = pd.read_parquet(path)
    except Exception as exc:  # pyarrow raises several kinds for a damaged file
        raise WbcError(f"{path}: not a readable results file ({exc}); move it away") from exc
    rows = []
    for record in frame.to_dict("records"):
        rows.append({k: (None if _is_missing(v) else _plain(v)) for k, v in record.items()})
    return rows


def _plain(value: Any) -> Any:
    if hasattr(value, "item") and getattr(value, "ndim", 1) == 0:
        return value.item()
    return value


class ResultsWriter:
    """Keeps the rows of a study and rewrites ``results.parquet`` as they come.

    Args:
        path: the dataset file.
        order: run ids in the study's order (rows are written in that order; rows of other
            ids come after).
        rows: rows already known (those kept from an earlier invocation).
    """

    def __init__(self, path: Path, order: Iterable[str], rows: Iterable[Mapping[str, Any]] = ()):
        self.path = Path(path)
        self.order = list(order)
        self.rows: dict[str, dict[str, Any]] = {str(r["run_id"]): dict(r) for r in rows}
        self._last = 0.0
        self._gap = FLUSH_INTERVAL_S
        self._dirty = bool(self.rows)

    def put(self, row: Mapping[str, Any]) -> None:
        """Add or replace the row of a run."""
        self.rows[str(row["run_id"])] = dict(row)
        self._dirty = True

    def ordered(self) -> list[dict[str, Any]]:
        """The rows in the study's order."""
        known = [self.rows[i] for i in self.order if i in self.rows]
        rest = [r for i, r in self.rows.items() if i not in set(self.order)]
        return known + rest

    def flush(self, force: bool = False) -> bool:
        """Rewrite the file if rows changed (and, unless ``force``, the interval passed).

        Returns:
            Whether the file was written.
        """
        if not self._dirty or (not force and time.monotonic() - self._last < self._gap):
            return False
        t0 = time.monotonic()
        rows = self.ordered()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        if rows:
            to_frame(rows).to_parquet(tmp, index=False)
            os.replace(tmp, self.path)
        elif self.path.exists():
            self.path.unlink()
        self._last = time.monotonic()
        self._gap = max(FLUSH_INTERVAL_S, 10.0 * (self._last - t0))
        self._dirty = False
        return True
