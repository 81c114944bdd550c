"""A run directory with its artifacts: the figures, the replay and the report page.

:func:`write_run` is what the command line and a notebook call after
:func:`wbc.runs.runner.run`; it gives the run directory (:func:`wbc.runs.rundir.write_run_dir`,
which imports none of them) the writers of this wing.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from wbc.core.extras import how_to_add, missing
from wbc.runs.rundir import RunFileWriter, write_run_dir

if TYPE_CHECKING:
    from wbc.runs.runner import RunRecord


def _without(extra: str, what: str) -> bool:
    """Whether ``extra`` is missing; if so, say in one line that ``what`` is not written."""
    module = missing(extra)
    if module is not None:
        print(f"warning: {what} not written: it needs {how_to_add(extra, module)}", file=sys.stderr)
    return module is not None


def _figures(folder: Path, record: RunRecord) -> None:
    if _without("figures", "the figures"):
        return
    from wbc.viz.figures import write_figures  # matplotlib: only when writing

    write_figures(folder, record)


def _replay(folder: Path, record: RunRecord) -> None:
    if _without("meshes", "replay.html"):
        return
    from wbc.viz.replay import write_replay  # meshcat and the meshes: only when writing

    write_replay(folder, record)


def _report(folder: Path, record: RunRecord) -> None:
    from wbc.viz.report import write_run_report

    write_run_report(folder, record)


def write_run(
    record: RunRecord,
    out: str | Path,
    artifacts: bool = True,
    also: Sequence[Callable[[Path, RunRecord], None]] = (),
) -> Path:
    """Write a run directory: the scenario, time series, metrics, artifacts and the report.

    Args:
        record: the finished (or stopped, or interrupted) run.
        out: the run directory (an earlier run directory there is replaced whole; any other
            folder is refused, see :mod:`wbc.runs.rundir`).
        artifacts: also write the figures (PNG) and ``replay.html``, skipped if a Ctrl-C comes
            while writing or if their extra (``figures``, ``meshes``) is not installed, which a
            warning names; ``report.html`` is always written, last, and shows what there is.
        also: more writers of the run's files (:func:`wbc.runs.mcap_log.write_run_mcap`).

    Returns:
        The run directory.
    """
    writers: list[RunFileWriter] = [RunFileWriter(w) for w in also]
    if artifacts:
        writers[:0] = [
            RunFileWriter(_figures, skipped_when_interrupted=True),
            RunFileWriter(_replay, skipped_when_interrupted=True),
        ]
    return write_run_dir(record, out, [*writers, RunFileWriter(_report)])
