"""The run directory: the resolved scenario, the time series, the metrics, figures, replay, report.

Called by the command line and by the API after :func:`wbc.runner.run`; the loop itself writes
nothing. The destination is checked before any work (:func:`check_out_dir`), and a run directory
is written whole into a hidden temporary folder beside it and then moved into place, so a crash
never leaves a half-written file under the final name and a rerun never mixes old and new files.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
from pathlib import Path

from wbc.errors import WbcError
from wbc.runner import RunRecord
from wbc.timeseries import write_parquet


class OutputError(WbcError):
    """The run directory cannot be written where asked.

    Attributes:
        path: the requested directory.
        cause: why not.
    """

    def __init__(self, path: str | Path, cause: str):
        self.path, self.cause = Path(path), cause
        super().__init__(f"--out {path}: {cause}")


def check_out_dir(out: str | Path) -> Path:
    """Check, before a run, that ``out`` can become its run directory.

    It may not exist yet, or be a directory (it is replaced whole when the run is written); it
    may not be a file or lie under one, and its parent must be writable.

    Raises:
        OutputError: naming the place and the cause.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputError(out, "is an existing file, not a directory")
    parent = out.parent
    for p in (parent, *parent.parents):
        if p.exists():
            if not p.is_dir():
                raise OutputError(out, f"{p} is a file, not a directory")
            break
    try:
        parent.mkdir(parents=True, exist_ok=True)
        probe = tempfile.mkdtemp(prefix=f".{out.name}.check-", dir=parent)
        os.rmdir(probe)
    except OSError as exc:
        raise OutputError(out, f"cannot write there ({exc.strerror or exc})") from None
    return out


def write_run(record: RunRecord, out: str | Path, artifacts: bool = True) -> Path:
    """Write ``scenario.yaml``, ``timeseries.parquet``, ``metrics.json``, artifacts and report.

    Everything is written into a temporary folder beside ``out``, which then replaces ``out``
    (an earlier run directory there is removed whole).

    Args:
        record: the finished (or stopped, or interrupted) run.
        out: the run directory.
        artifacts: also write the figures (PNG) and ``replay.html``; ``report.html``
            (:mod:`wbc.report`) is always written and shows what there is.

    Returns:
        The run directory.

    Raises:
        OutputError: ``out`` cannot be written.
    """
    out = check_out_dir(out)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.writing-", dir=out.parent))
    try:
        (tmp / "scenario.yaml").write_text(record.scenario.to_yaml())
        write_parquet(tmp / "timeseries.parquet", record.columns)
        text = json.dumps(record.metrics, indent=2, sort_keys=False) + "\n"
        (tmp / "metrics.json").write_text(text)
        if artifacts:
            from wbc.figures import write_figures
            from wbc.viz.replay import write_replay

            write_figures(tmp, record)
            write_replay(tmp, record)
        from wbc.report import write_run_report

        write_run_report(tmp, record)
        old = None
        if out.exists():
            old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
            os.replace(out, old / out.name)
        os.replace(tmp, out)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out
