"""Progress of a study: a bar over the finished runs with the count of failures so far.

On a terminal a ``tqdm`` bar (``12/100 runs, 2 failed``); otherwise (a log, CI) one line per
finished run with its whole time on its worker (:func:`run_line`). A failure is a run that ended
in a safety stop, raised or was lost.
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from typing import Any, TextIO


def _seconds(value: float) -> str:
    """A duration [s] with two decimals below 10 s (a short run's loop is not 0.0 s)."""
    return f"{value:.2f} s" if value < 10.0 else f"{value:.1f} s"


def run_line(row: Mapping[str, Any]) -> str:
    """A finished run in words: its status and its whole time on its worker.

    The time is ``task_wall_s`` [s]: loading the scenario, building the run (the first contact
    run of a worker compiles the contact law), the control loop and writing the run directory,
    so that the lines of a study add up to its wall time (per worker); the control loop alone
    (``wall_s``) is in brackets.
    """
    status = row.get("status")
    state = "completed" if status == "completed" else f"{status} ({row.get('stop_reason')})"
    task, loop = row.get("task_wall_s"), row.get("wall_s")
    if task is None or row.get("worker") is None:  # lost, or refused before reaching a worker
        return state
    text = f"{state}, {_seconds(task)} on its worker"
    if status == "error" or loop is None:  # raised: no loop to speak of
        return text
    return f"{text} (control loop {_seconds(loop)})"


class StudyProgress:
    """Reports finished runs.

    Args:
        total: runs to compute in this invocation.
        enabled: report at all.
        stream: where to (default stderr).
        bar: draw a bar (default: when ``stream`` is a terminal).
    """

    def __init__(
        self,
        total: int,
        enabled: bool = True,
        stream: TextIO | None = None,
        bar: bool | None = None,
    ):
        self.total = total
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0
        self.failed = 0
        self._bar = None
        use_bar = self.stream.isatty() if bar is None else bar
        if enabled and use_bar and total:
            from tqdm import tqdm

            self._bar = tqdm(total=total, unit="run", file=self.stream, desc="runs")
            self._bar.set_postfix_str("0 failed")

    def update(self, row: Mapping[str, Any]) -> None:
        """Count one finished run (its dataset row)."""
        self.done += 1
        status = row.get("status")
        if status != "completed":
            self.failed += 1
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.update(1)
            self._bar.set_postfix_str(f"{self.failed} failed")
            return
        print(
            f"  [{self.done}/{self.total}, {self.failed} failed] {row.get('run_id')}: "
            f"{run_line(row)}",
            file=self.stream,
            flush=True,
        )

    def close(self) -> None:
        """Close the bar."""
        if self._bar is not None:
            self._bar.close()
            self._bar = None
